//! `fleet-link`: see the library crate ([`fleet_link::process`]) and docs/fleet.md.
//! `fleet-link status ...` is the status tool ([`fleet_link::status`]).

fn main() -> std::process::ExitCode {
    let mut args = std::env::args();
    if std::env::args().nth(1).as_deref() == Some("status") {
        let program = args.next().unwrap_or_default();
        let rest = args.skip(1);
        return std::process::ExitCode::from(fleet_link::status::main(std::iter::once(program).chain(rest)));
    }
    lightseek_runtime::main::<fleet_link::process::FleetLink>()
}
