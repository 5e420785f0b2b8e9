//! The one control tick and the controller's config (being moved here from `lightseekd`).
