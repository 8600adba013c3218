//! Replays every exchange of sdk-vectors.json (recorded from the official ROBOTIS
//! dynamixel-sdk 4.1.0) byte for byte against the emulated bus, error statuses on.

use dynamixel::hex;
use dynamixel::table::HARDWARE_ERROR_STATUS;

fn unhex(text: &str) -> Vec<u8> {
    hex::decode(text).expect("the vectors are hex")
}
use dynamixel::{Bus, BusSettings, Device, Model};


fn vectors() -> Vec<serde_json::Value> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/sdk-vectors.json");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v["vectors"].as_array().unwrap().clone()
}

/// The initial bus of the recording: ID 1 XM430-W350, ID 2 MX-106, ID 3 XM430-W350.
fn recorded_bus(settings: BusSettings) -> Bus {
    let mut bus = Bus::new(1_000_000, settings);
    bus.add(Device::new(Model::Xm430W350, 1));
    bus.add(Device::new(Model::Mx106, 2));
    bus.add(Device::new(Model::Xm430W350, 3));
    bus
}

#[test]
fn every_recorded_exchange_replays_byte_for_byte() {
    let mut bus = recorded_bus(BusSettings { answer_errors: true });
    let mut checked = 0;
    for v in vectors() {
        let name = v["name"].as_str().unwrap();
        if v["inject"].as_bool() == Some(true) {
            // "set Hardware Error Status(70)=0x20 (overload) on ID3"
            bus.devices.get_mut(&3).unwrap().table.set(HARDWARE_ERROR_STATUS, 0x20);
            continue;
        }
        let request = unhex(v["request_hex"].as_str().unwrap());
        let t = bus.transact(&request);
        assert_eq!(hex::encode(&t.response), v["expected_response_hex"].as_str().unwrap(), "vector {name}: {}", v["what"]);
        // Servos drop a partial packet after a silence; the recording waited between exchanges.
        bus.silence();
        checked += 1;
    }
    assert_eq!(checked, 57);
}

#[test]
fn firmware_default_is_silence_on_crc_errors_and_unknown_instructions() {
    let mut bus = recorded_bus(BusSettings::default());
    for name in ["bad_crc_ping", "unknown_instruction", "length_too_short"] {
        let v = vectors().into_iter().find(|v| v["name"] == name).unwrap();
        let t = bus.transact(&unhex(v["request_hex"].as_str().unwrap()));
        assert!(t.response.is_empty(), "{name}: {}", hex::encode(&t.response));
        bus.silence();
    }
    // A good ping still answers.
    let t = bus.transact(&unhex("fffffd0001030001194e"));
    assert_eq!(hex::encode(&t.response), "fffffd000107005500fc032e1d43");
}

#[test]
fn rejected_packets_change_nothing() {
    let mut bus = recorded_bus(BusSettings { answer_errors: true });
    let before: Vec<Vec<u8>> = bus.devices.values().map(|d| d.read(0, 147).unwrap()).collect();
    for name in ["write_read_only", "write_goal_over_limit", "write_partial_item", "write_bad_operating_mode", "bad_crc_sync_write", "read_wrong_param_count", "length_too_short"] {
        let v = vectors().into_iter().find(|v| v["name"] == name).unwrap();
        bus.transact(&unhex(v["request_hex"].as_str().unwrap()));
        bus.silence();
    }
    let after: Vec<Vec<u8>> = bus.devices.values().map(|d| d.read(0, 147).unwrap()).collect();
    assert_eq!(before, after);
}

#[test]
fn transaction_time_follows_the_wire_formula() {
    // 18-servo sync write of goal positions + sync read of present positions at 1 Mbps,
    // Return Delay Time 0: (104 + 32 + 18 x 15) bytes x 10 bits / 1e6 = 4.06 ms.
    let mut bus = Bus::new(1_000_000, BusSettings::default());
    for id in 1..=18 {
        let mut d = Device::new(Model::Mx106, id);
        d.table.set(dynamixel::table::RETURN_DELAY_TIME, 0);
        bus.add(d);
    }
    let mut params = vec![116, 0, 4, 0];
    for id in 1..=18u8 {
        params.push(id);
        params.extend(2048i32.to_le_bytes());
    }
    let write = dynamixel::codec::encode(0xFE, 0x83, &params);
    let mut rparams = vec![132, 0, 4, 0];
    rparams.extend(1..=18u8);
    let read = dynamixel::codec::encode(0xFE, 0x82, &rparams);
    assert_eq!((write.len(), read.len()), (104, 32));
    let tw = bus.transact(&write);
    let tr = bus.transact(&read);
    assert!(tw.response.is_empty());
    assert_eq!(tr.response.len(), 18 * 15);
    let total = tw.duration + tr.duration;
    assert!((total - 4.06e-3).abs() < 1e-9, "{total}");
    // With the default Return Delay Time (250 x 2 us) each of the 18 replies waits 0.5 ms more.
    let mut slow = Bus::new(1_000_000, BusSettings::default());
    for id in 1..=18 {
        slow.add(Device::new(Model::Mx106, id));
    }
    let t = slow.transact(&read);
    assert!((t.duration - (tr.duration + 18.0 * 500e-6)).abs() < 1e-9);
}

#[test]
fn each_status_is_built_when_its_servo_answers() {
    // A sync read of 3 servos at 1 Mbps, Return Delay Time 10 (20 us): the request is 17
    // bytes (170 us); servo k builds its status after the request, the k statuses before
    // it (15 bytes, 150 us each) and k + 1 Return Delay Times. What it reports is what
    // the sensing hook set at that moment.
    let mut bus = Bus::new(1_000_000, BusSettings::default());
    for id in 1..=3 {
        let mut d = Device::new(Model::Mx106, id);
        d.table.set(dynamixel::table::RETURN_DELAY_TIME, 10);
        bus.add(d);
    }
    let mut rparams = vec![132, 0, 4, 0];
    rparams.extend(1..=3u8);
    let read = dynamixel::codec::encode(0xFE, 0x82, &rparams);
    let mut seen = Vec::new();
    let t = bus.transact_sensing(&read, &mut |id, at, d| {
        seen.push((id, at));
        d.table.set(dynamixel::table::PRESENT_POSITION, (at * 1e7).round() as i64);
    });
    assert_eq!(seen.len(), 3);
    for (k, &(id, at)) in seen.iter().enumerate() {
        let want = 170e-6 + k as f64 * 150e-6 + (k + 1) as f64 * 20e-6;
        assert_eq!(id, k as u8 + 1);
        assert!((at - want).abs() < 1e-12, "servo {id}: {at} s, want {want} s");
    }
    let readings = dynamixel::instructions::readings(&t.response, &[1, 2, 3]);
    for (r, &(_, at)) in readings.iter().zip(&seen) {
        let pos = i32::from_le_bytes(r.as_ref().unwrap().data[..4].try_into().unwrap());
        assert_eq!(pos as i64, (at * 1e7).round() as i64);
    }
    // The last status ends the transaction.
    assert!((t.duration - (seen[2].1 + 150e-6)).abs() < 1e-12, "{}", t.duration);
}

/// The fuzzer's property over a fixed corpus: the recorded requests, each mutated many
/// times (bit flips, truncations, splices), and random bytes. Deterministic.
#[test]
fn parser_and_bus_survive_a_mutated_corpus() {
    let seeds: Vec<Vec<u8>> = vectors().iter().filter_map(|v| v["request_hex"].as_str()).map(unhex).collect();
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut inputs = 0;
    for round in 0..400 {
        for seed in &seeds {
            let mut d = seed.clone();
            match round % 4 {
                0 => {
                    let i = next() as usize % d.len();
                    d[i] ^= 1 << (next() % 8);
                }
                1 => d.truncate(next() as usize % (d.len() + 1)),
                2 => {
                    let other = &seeds[next() as usize % seeds.len()];
                    d.extend_from_slice(&other[..next() as usize % (other.len() + 1)]);
                }
                _ => d = (0..next() % 64).map(|_| next() as u8).collect(),
            }
            dynamixel::fuzzing::check(&d);
            inputs += 1;
        }
    }
    assert!(inputs > 20_000);
}

#[test]
fn a_joint_servo_supports_the_modes_the_simulator_gives_a_law() {
    // Velocity (1), position (3), extended position (4), current-based position (5):
    // sim::hardware's laws; current (0) and PWM (16) are refused.
    for model in [Model::Mx106, Model::Xm430W350] {
        let mut d = Device::new(model, 1);
        d.ideal = false;
        for mode in [1u8, 4, 5, 3] {
            assert_eq!(d.write(11, &[mode]), Ok(()), "{model:?} mode {mode}");
        }
        for mode in [0u8, 16] {
            assert_eq!(d.write(11, &[mode]), Err(0x04), "{model:?} mode {mode}");
        }
        assert_eq!(d.table.get(11), 3);
    }
}
