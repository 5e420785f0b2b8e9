//! The light-sensor serial line protocol, sans IO.
//!
//! A microcontroller streams `$LUX,<seq>,<ms>,<value>*XX\r\n` lines at 115200 8N1, a
//! `$LUXBOOT` banner after each boot and `$LUXERR` lines when its sensor does not
//! answer; `docs/sensor-protocol.md` is the specification. [`LineParser`] turns raw serial
//! bytes into [`Event`]s (samples, gaps, resets, rejects with counters) using one fixed
//! 80-byte buffer; the `format_*` functions write the same lines for the fake sensor.
//! `no_std` and allocation-free, so nothing here can allocate per line.
//!
//! ```
//! use lightseek_lux::{Event, LineParser, MAX_FORMATTED_LEN, ParserConfig, Record, format_sample};
//!
//! let mut parser = LineParser::new(ParserConfig::default());
//! let mut line = [0u8; MAX_FORMATTED_LEN];
//! let n = format_sample(7, 1_234, 412.5, &mut line)?;
//! assert_eq!(&line[..n], b"$LUX,7,1234,412.50*42\r\n");
//!
//! let mut lux = Vec::new();
//! // Bytes may arrive split anywhere; events come when a line completes.
//! for chunk in line[..n].chunks(5) {
//!     parser.push_bytes(chunk, &mut |event| {
//!         if let Event::Line(Record::Sample { value, .. }) = event {
//!             lux.push(value);
//!         }
//!     });
//! }
//! assert_eq!(lux, [412.5]);
//! assert_eq!(parser.stats().samples, 1);
//! # Ok::<(), lightseek_lux::FormatError>(())
//! ```
#![no_std]

pub mod checksum;
pub mod config;
pub mod error_code;
pub mod event;
pub mod format;
pub mod number;
pub mod parser;
pub mod record;
pub mod reject;
pub mod sequence;
pub mod stats;
pub mod wire;

pub use checksum::checksum;
pub use config::{ConfigError, DEFAULT_MAX_VALUE, ParserConfig};
pub use event::{Event, ResetReason};
pub use format::{FormatError, MAX_FORMATTED_LEN, format_boot, format_error, format_frame, format_sample};
pub use parser::LineParser;
pub use record::{Record, SensorKind, parse_line};
pub use reject::RejectKind;
pub use sequence::{SeqVerdict, SequenceTracker};
pub use stats::ParserStats;
pub use wire::{BAUD_RATE, MAX_LINE_LEN};
