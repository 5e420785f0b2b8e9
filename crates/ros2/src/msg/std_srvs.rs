//! `std_srvs/Trigger`, the start/pause/resume services.

use serde::{Deserialize, Serialize};

/// `std_srvs/Trigger_Request`. An empty request carries one placeholder byte on the wire
/// (`structure_needs_at_least_one_member`, as rosidl generates for every empty message).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TriggerRequest {
    /// The placeholder, 0.
    pub structure_needs_at_least_one_member: u8,
}

/// `std_srvs/Trigger_Response`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TriggerResponse {
    /// The request was carried out.
    pub success: bool,
    /// What happened, or why not.
    pub message: String,
}

/// The service type's package and name (`std_srvs`, `Trigger`).
pub const TRIGGER: (&str, &str) = ("std_srvs", "Trigger");
