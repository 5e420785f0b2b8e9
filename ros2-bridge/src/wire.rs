//! ros2-client wants its `Message` trait on what it carries; the messages live in
//! `lightseek-ros2`, which links no DDS, so they travel in this transparent wrapper (the
//! same bytes on the wire).

use serde::{Deserialize, Serialize};

/// A `lightseek-ros2` message as a ros2-client message.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Wire<T>(pub T);

impl<T: Serialize + serde::de::DeserializeOwned> ros2_client::Message for Wire<T> {}
