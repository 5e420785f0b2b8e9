//! The lab's library: the process-stack orchestration (`lightseek-lab demo`, soak, bench and
//! the loopback tests), the ground-truth judge they share, and the bench report's document
//! type. Nothing here is on the robot: the ops tool (`lightseek`, cli/) does not link it.

pub mod latency_report;
pub mod stack;
pub mod truth;
