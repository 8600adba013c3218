//! The `dynamixel2` crate (a second, independent client) drives an emulated bus over a
//! pseudo-terminal; its packets are byte-identical to the official SDK's.
#![cfg(unix)]

use dynamixel2::instructions::{BulkReadData, SyncWriteData};
use dynamixel::hex;
use dynamixel::pty::Pty;
use dynamixel::{Bus, BusSettings, Device, Model};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;


#[test]
fn dynamixel2_pings_writes_and_reads_the_emulated_servos() {
    let mut bus = Bus::new(1_000_000, BusSettings::default());
    bus.add(Device::new(Model::Xm430W350, 1));
    bus.add(Device::new(Model::Mx106, 2));
    bus.add(Device::new(Model::Xm430W350, 3));
    let mut pty = Pty::open().unwrap();
    let path = pty.path.clone();
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let server = std::thread::spawn(move || {
        let mut received = Vec::new();
        while !stop2.load(Ordering::Relaxed) {
            let bytes = pty.read_available();
            if bytes.is_empty() {
                std::thread::sleep(std::time::Duration::from_micros(100));
                continue;
            }
            received.extend_from_slice(&bytes);
            let t = bus.transact(&bytes);
            if !t.response.is_empty() {
                pty.write_all(&t.response).unwrap();
            }
        }
        (bus, received)
    });

    let mut client = dynamixel2::Bus::open(&path, 1_000_000).unwrap();
    let ping = client.ping(2).unwrap();
    assert_eq!((ping.motor_id, ping.data.model, ping.data.firmware), (2, 321, 45));
    assert_eq!(client.read_u16(1, 84).unwrap().data, 800); // XM Position P Gain default
    for id in 1..=3 {
        client.write_u8(id, 64, 1).unwrap(); // torque on
    }
    client
        .sync_write_u32(116, [SyncWriteData { motor_id: 1, data: 1000u32 }, SyncWriteData { motor_id: 2, data: 2000 }, SyncWriteData { motor_id: 3, data: 3000 }])
        .unwrap();
    let read = client.sync_read_u32(&[1, 2, 3], 132).unwrap();
    let values: Vec<(u8, u32)> = read.iter().map(|r| (r.motor_id, r.data)).collect();
    assert_eq!(values, vec![(1, 1000), (2, 2000), (3, 3000)]);
    // dynamixel2 0.9.1's bulk_read writes each (id, address, count) at offset i instead
    // of 5·i, so its packet asks ID 1 for 146 bytes at 770 and the emulator answers with an
    // Access Error, as a servo would. The official SDK's bulk read is tested in
    // tests/sdk_vectors.rs and tests/suite/sdk_pty.rs.
    let bulk = client.bulk_read(&[BulkReadData { motor_id: 1, address: 132, count: 4 }, BulkReadData { motor_id: 2, address: 144, count: 2 }]);
    assert!(bulk.is_err());
    // A write the firmware rejects comes back as the error it is.
    assert!(client.write_u32(1, 116, 5000).is_err(), "Goal Position beyond the Max Position Limit");

    stop.store(true, Ordering::Relaxed);
    let (bus, received) = server.join().unwrap();
    assert_eq!(bus.devices[&1].table.get(116), 1000);
    // Byte-identical to the SDK's (sdk-vectors.json `ping_id2`, `sync_write_goal_positions`).
    let sent = hex::encode(&received);
    assert!(sent.starts_with("fffffd00020300011972"), "{sent}");
    assert!(sent.contains("fffffd00fe1600837400040001e803000002d007000003b80b00003d01"), "{sent}");
}
