//! Why an emulator could not be built or could not update its own control table.

use lightseek_dxl::EncodeError;
use lightseek_dxl::device::TableError;

/// What went wrong inside an emulator. A refused item means the table layout and the
/// emulator disagree: a bug reported instead of booting a device with zeroed items.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum EmuError {
    /// Building the table or setting one of its items failed.
    #[error("{device} control table, item `{item}`: {source}")]
    Table {
        /// Which emulator (`OpenCR`, `XL430 id 1`, ...).
        device: &'static str,
        /// The item being defined or set.
        item: &'static str,
        /// What the table said.
        #[source]
        source: TableError,
    },
    /// The replies to one instruction did not fit the reply buffer.
    #[error("reply does not fit: {0}")]
    Reply(#[from] EncodeError),
}
