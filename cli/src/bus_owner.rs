//! Who owns the bus: iceoryx2 opens services only for their owner, so a node that cannot be
//! created is usually another user's bus; say whose and how to look at it.

use lightseek_bus::iceoryx2::config::Config;

/// The user name of `uid` from /etc/passwd (the robot's build links no libc wrapper).
fn user_name(uid: u32) -> String {
    let passwd = std::fs::read_to_string("/etc/passwd").unwrap_or_default();
    passwd
        .lines()
        .find_map(|l| {
            let f: Vec<&str> = l.split(':').collect();
            (f.len() > 2 && f[2].parse() == Ok(uid)).then(|| f[0].to_owned())
        })
        .unwrap_or_else(|| format!("uid {uid}"))
}

/// iceoryx2's node creation failed: if its directory belongs to someone else, say whose bus
/// it is and how to look at it.
pub(crate) fn node_error(e: lightseek_bus::NodeError) -> anyhow::Error {
    use std::os::unix::fs::MetadataExt;
    let root = Config::global_config().global.root_path().to_string();
    let owner = std::fs::metadata(&root).map(|m| m.uid()).ok();
    let me = std::fs::metadata("/proc/self").map(|m| m.uid()).ok();
    match (owner, me) {
        (Some(owner), Some(me)) if owner != me => {
            let user = user_name(owner);
            anyhow::anyhow!(
                "the lightseek bus ({root} and its shared memory) belongs to user `{user}`, and iceoryx2 opens \
                 services only for their owner; run it as that user:\n  sudo -u {user} lightseek status\n({e})"
            )
        }
        _ => anyhow::Error::new(e),
    }
}
