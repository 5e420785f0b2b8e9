//! The fleet's Zenoh key expressions (docs/fleet.md): one state key and one liveliness token
//! per robot, under a versioned root, so a version-2 message can live beside version 1 and
//! access control can name a robot's keys.

/// Every version-1 key starts with this.
pub const ROOT: &str = "lightseek/fleet/v1";
/// Subscribes to every robot's state.
pub const STATE_SELECTOR: &str = "lightseek/fleet/v1/*/state";
/// Subscribes to every robot's liveliness token.
pub const ALIVE_SELECTOR: &str = "lightseek/fleet/v1/*/alive";

/// What a key names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeyKind {
    /// `<root>/<id>/state`: the fleet message.
    State,
    /// `<root>/<id>/alive`: the liveliness token.
    Alive,
}

/// The key robot `id` publishes its messages on.
pub fn state_key(id: u16) -> String {
    format!("{ROOT}/{id}/state")
}

/// The key of robot `id`'s liveliness token.
pub fn alive_key(id: u16) -> String {
    format!("{ROOT}/{id}/alive")
}

/// The robot id and kind of a version-1 key; `None` for anything else (another version, a
/// malformed id, id 0, extra segments).
pub fn parse_key(key: &str) -> Option<(u16, KeyKind)> {
    let rest = key.strip_prefix(ROOT)?.strip_prefix('/')?;
    let (id, kind) = rest.split_once('/')?;
    let kind = match kind {
        "state" => KeyKind::State,
        "alive" => KeyKind::Alive,
        _ => return None,
    };
    // Decimal digits only: no sign, no leading zeros that would give one robot two keys.
    if id.is_empty() || !id.bytes().all(|c| c.is_ascii_digit()) || (id.len() > 1 && id.starts_with('0')) {
        return None;
    }
    let id: u16 = id.parse().ok()?;
    (id != 0).then_some((id, kind))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_round_trip_and_strangers_are_refused() {
        assert_eq!(state_key(3), "lightseek/fleet/v1/3/state");
        assert_eq!(alive_key(65535), "lightseek/fleet/v1/65535/alive");
        assert_eq!(parse_key(&state_key(3)), Some((3, KeyKind::State)));
        assert_eq!(parse_key(&alive_key(12)), Some((12, KeyKind::Alive)));
        for bad in [
            "lightseek/fleet/v2/3/state",
            "lightseek/fleet/v1/0/state",
            "lightseek/fleet/v1/03/state",
            "lightseek/fleet/v1/+3/state",
            "lightseek/fleet/v1/65536/state",
            "lightseek/fleet/v1/3/state/x",
            "lightseek/fleet/v1/3",
            "lightseek/fleet/v1//state",
            "lightseek/fleet/v13/state",
        ] {
            assert_eq!(parse_key(bad), None, "{bad}");
        }
    }
}
