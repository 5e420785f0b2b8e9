//! OpenCR and XL430 control-table layouts: sorted, disjoint, at the documented addresses.

use lightseek_dxl::table::{Access, Item, opencr, xl430};

fn assert_sorted_disjoint(items: &[Item], table_len: usize) {
    for pair in items.windows(2) {
        assert!(pair[0].end() <= pair[1].address, "{} overlaps {}", pair[0].name, pair[1].name);
    }
    for item in items {
        assert!(usize::from(item.end()) <= table_len, "{} past the table", item.name);
        assert!(matches!(item.size, 1 | 2 | 4), "{} has size {}", item.name, item.size);
        assert_ne!(item.access, Access::Reserved, "{} is reserved", item.name);
    }
}

#[test]
fn opencr_layout_matches_the_turtlebot3_node() {
    assert_eq!((opencr::ID, opencr::MODEL), (200, 0x5000));
    let pairs = [
        (opencr::MODEL_NUMBER, 0, 2, Access::Read),
        (opencr::FIRMWARE_VERSION, 6, 1, Access::Read),
        (opencr::ID_ITEM, 7, 1, Access::Read),
        (opencr::BAUD_RATE, 8, 1, Access::Read),
        (opencr::MILLIS, 10, 4, Access::Read),
        (opencr::DEVICE_STATUS, 18, 1, Access::Read),
        (opencr::HEARTBEAT, 19, 1, Access::ReadWrite),
        (opencr::BATTERY_VOLTAGE, 42, 4, Access::Read),
        (opencr::PRESENT_VELOCITY_LEFT, 128, 4, Access::Read),
        (opencr::PRESENT_VELOCITY_RIGHT, 132, 4, Access::Read),
        (opencr::PRESENT_POSITION_LEFT, 136, 4, Access::Read),
        (opencr::PRESENT_POSITION_RIGHT, 140, 4, Access::Read),
        (opencr::MOTOR_TORQUE_ENABLE, 149, 1, Access::ReadWrite),
        (opencr::CMD_VELOCITY_LINEAR_X, 150, 4, Access::ReadWrite),
        (opencr::CMD_VELOCITY_ANGULAR_Z, 170, 4, Access::ReadWrite),
        (opencr::PROFILE_ACCELERATION_LEFT, 174, 4, Access::ReadWrite),
        (opencr::PROFILE_ACCELERATION_RIGHT, 178, 4, Access::ReadWrite),
    ];
    for (item, address, size, access) in pairs {
        assert_eq!((item.address, item.size, item.access), (address, size, access), "{}", item.name);
    }
    assert_eq!((opencr::CMD_VELOCITY_ADDRESS, opencr::CMD_VELOCITY_LEN), (150, 24));
    assert_eq!((opencr::POLL_ADDRESS, opencr::POLL_LEN), (10, 172));
    assert_sorted_disjoint(opencr::ITEMS, opencr::TABLE_LEN);
    // Address 14 (micros in the node, debug mode in the firmware) stays undefined.
    assert!(opencr::ITEMS.iter().all(|i| !(i.address..i.end()).contains(&14)));
}

#[test]
fn xl430_layout_matches_the_e_manual() {
    assert_eq!((xl430::LEFT_ID, xl430::RIGHT_ID, xl430::MODEL), (1, 2, 1060));
    let pairs = [
        (xl430::ID_ITEM, 7, 1),
        (xl430::BAUD_RATE, 8, 1),
        (xl430::DRIVE_MODE, 10, 1),
        (xl430::OPERATING_MODE, 11, 1),
        (xl430::VELOCITY_LIMIT, 44, 4),
        (xl430::TORQUE_ENABLE, 64, 1),
        (xl430::BUS_WATCHDOG, 98, 1),
        (xl430::GOAL_VELOCITY, 104, 4),
        (xl430::PRESENT_VELOCITY, 128, 4),
        (xl430::PRESENT_POSITION, 132, 4),
    ];
    for (item, address, size) in pairs {
        assert_eq!((item.address, item.size), (address, size), "{}", item.name);
    }
    assert_eq!(xl430::PRESENT_POSITION.access, Access::Read);
    assert_eq!(xl430::GOAL_VELOCITY.access, Access::ReadWrite);
    assert_eq!((xl430::OPERATING_MODE_VELOCITY, xl430::BAUD_1M, xl430::RAM_START), (1, 3, 64));
    assert_sorted_disjoint(xl430::ITEMS, xl430::TABLE_LEN);
}

#[test]
fn a_write_overlaps_an_item_when_any_byte_is_shared() {
    let goal = xl430::GOAL_VELOCITY; // 104..108
    assert!(goal.overlaps(104, 4));
    assert!(goal.overlaps(100, 5)); // ends on its first byte
    assert!(goal.overlaps(107, 1)); // its last byte
    assert!(goal.overlaps(64, 100)); // a block around it
    assert!(!goal.overlaps(100, 4)); // ends just before
    assert!(!goal.overlaps(108, 4)); // starts just after
    assert!(!goal.overlaps(104, 0));
}
