//! The wire layouts docs/protocol.md states: size, alignment and offset of every field of every
//! payload type, the iceoryx2 type names, the enum values, the service names and the limits. A
//! change to any of them fails here until the document is changed with it.

use iceoryx2::prelude::ZeroCopySend;
use proto::case::{SolverKind, INNER_BASE};
use proto::channel::{run_prefix, service_name};
use proto::payload::*;
use std::mem::{align_of, offset_of, size_of};

/// iceoryx2's identifier of a payload or header type (what a foreign implementation must
/// declare for its own definition of the type).
fn type_name<T: ZeroCopySend + ?Sized>() -> &'static str {
    // SAFETY: reading the name has no precondition; the trait's safety contract concerns the
    // layout, which this file checks.
    unsafe { <T as ZeroCopySend>::type_name() }
}

#[test]
fn command_layout() {
    assert_eq!(size_of::<Command>(), 40);
    assert_eq!(align_of::<Command>(), 8);
    assert_eq!(offset_of!(Command, kind), 0);
    assert_eq!(offset_of!(Command, flags), 4);
    assert_eq!(offset_of!(Command, seq), 8);
    assert_eq!(offset_of!(Command, iteration), 16);
    assert_eq!(offset_of!(Command, steps), 24);
    assert_eq!(offset_of!(Command, tau), 32);
    assert_eq!(type_name::<Command>(), "td_Command_v1");
}

#[test]
fn bc_header_layout() {
    assert_eq!(size_of::<BcHeader>(), 48);
    assert_eq!(align_of::<BcHeader>(), 8);
    assert_eq!(offset_of!(BcHeader, run), 0);
    assert_eq!(offset_of!(BcHeader, iteration), 8);
    assert_eq!(offset_of!(BcHeader, region), 16);
    assert_eq!(offset_of!(BcHeader, kind), 20);
    assert_eq!(offset_of!(BcHeader, index), 24);
    assert_eq!(offset_of!(BcHeader, len), 28);
    assert_eq!(offset_of!(BcHeader, length_unit), 32);
    assert_eq!(offset_of!(BcHeader, velocity_unit), 40);
    assert_eq!(type_name::<BcHeader>(), "td_BcHeader_v1");
}

#[test]
fn point_value_layout() {
    assert_eq!(size_of::<PointValue>(), 32);
    assert_eq!(align_of::<PointValue>(), 8);
    assert_eq!(offset_of!(PointValue, x), 0);
    assert_eq!(offset_of!(PointValue, y), 8);
    assert_eq!(offset_of!(PointValue, u), 16);
    assert_eq!(offset_of!(PointValue, v), 24);
    assert_eq!(type_name::<PointValue>(), "td_PointValue_v1");
}

#[test]
fn sample_header_layout() {
    assert_eq!(size_of::<SampleHeader>(), 48);
    assert_eq!(align_of::<SampleHeader>(), 8);
    assert_eq!(offset_of!(SampleHeader, run), 0);
    assert_eq!(offset_of!(SampleHeader, seq), 8);
    assert_eq!(offset_of!(SampleHeader, iteration), 16);
    assert_eq!(offset_of!(SampleHeader, set), 24);
    assert_eq!(offset_of!(SampleHeader, len), 28);
    assert_eq!(offset_of!(SampleHeader, time), 32);
    assert_eq!(offset_of!(SampleHeader, window_steps), 40);
    assert_eq!(type_name::<SampleHeader>(), "td_SampleHeader_v1");
}

#[test]
fn sample_record_layout() {
    assert_eq!(size_of::<SampleRecord>(), 64);
    assert_eq!(align_of::<SampleRecord>(), 8);
    assert_eq!(offset_of!(SampleRecord, x), 0);
    assert_eq!(offset_of!(SampleRecord, y), 8);
    assert_eq!(offset_of!(SampleRecord, u), 16);
    assert_eq!(offset_of!(SampleRecord, v), 24);
    assert_eq!(offset_of!(SampleRecord, var_u), 32);
    assert_eq!(offset_of!(SampleRecord, var_v), 40);
    assert_eq!(offset_of!(SampleRecord, count), 48);
    assert_eq!(offset_of!(SampleRecord, density), 56);
    assert_eq!(type_name::<SampleRecord>(), "td_SampleRecord_v1");
}

#[test]
fn status_layout() {
    assert_eq!(STATUS_TEXT, 240);
    assert_eq!(size_of::<Status>(), 440);
    assert_eq!(align_of::<Status>(), 8);
    assert_eq!(offset_of!(Status, kind), 0);
    assert_eq!(offset_of!(Status, text_len), 4);
    assert_eq!(offset_of!(Status, solver), 8);
    // 4 bytes of padding at 12..16
    assert_eq!(offset_of!(Status, seq), 16);
    assert_eq!(offset_of!(Status, steps), 24);
    assert_eq!(offset_of!(Status, particles), 32);
    assert_eq!(offset_of!(Status, compute_s), 40);
    assert_eq!(offset_of!(Status, flux_correction), 48);
    assert_eq!(offset_of!(Status, text), 56);
    assert_eq!(offset_of!(Status, health), 296);
    assert_eq!(type_name::<Status>(), "td_Status_v5");
}

#[test]
fn health_layout() {
    assert_eq!(size_of::<Health>(), 144);
    assert_eq!(align_of::<Health>(), 8);
    assert_eq!(offset_of!(Health, flags), 0);
    assert_eq!(offset_of!(Health, blocks), 4);
    assert_eq!(offset_of!(Health, temperature), 8);
    assert_eq!(offset_of!(Health, dof), 16);
    assert_eq!(offset_of!(Health, temperature_target), 24);
    assert_eq!(offset_of!(Health, energy_drift), 32);
    assert_eq!(offset_of!(Health, density_mean), 40);
    assert_eq!(offset_of!(Health, density_max), 48);
    assert_eq!(offset_of!(Health, density_min), 56);
    assert_eq!(offset_of!(Health, density_steps), 64);
    assert_eq!(offset_of!(Health, inserted), 72);
    assert_eq!(offset_of!(Health, deleted), 80);
    assert_eq!(offset_of!(Health, initial_particles), 88);
    assert_eq!(offset_of!(Health, nonfinite), 96);
    assert_eq!(offset_of!(Health, failed_insertions), 104);
    assert_eq!(offset_of!(Health, density_max_at), 112);
    assert_eq!(offset_of!(Health, density_min_at), 128);
    assert_eq!(type_name::<Health>(), "td_Health_v3");
    assert_eq!((HEALTH_PRESENT, HEALTH_ENERGY), (1, 2));
}

#[test]
fn headerless_services_declare_the_unit_type() {
    // `cmd` and `status` have no user header: iceoryx2 records Rust's `()`
    assert_eq!(type_name::<()>(), "()");
    assert_eq!(size_of::<()>(), 0);
    assert_eq!(align_of::<()>(), 1);
}

#[test]
fn wire_values_of_the_enums() {
    let commands = [
        (CommandKind::Advance, 1),
        (CommandKind::Sample, 2),
        (CommandKind::Finish, 3),
        (CommandKind::Shutdown, 4),
        (CommandKind::Checkpoint, 5),
        (CommandKind::Restore, 6),
    ];
    for (k, v) in commands {
        assert_eq!(k as u32, v);
        assert_eq!(CommandKind::from_u32(v), Some(k));
    }
    assert_eq!(CommandKind::from_u32(0), None);
    assert_eq!(CommandKind::from_u32(7), None);
    for (k, v) in [
        (BcKind::Values, 0),
        (BcKind::Probes, 1),
        (BcKind::Stress, 2),
    ] {
        assert_eq!(k as u32, v);
    }
    let statuses = [
        (StatusKind::Ready, 1),
        (StatusKind::Done, 2),
        (StatusKind::Heartbeat, 3),
        (StatusKind::Error, 4),
        (StatusKind::Finished, 5),
    ];
    for (k, v) in statuses {
        assert_eq!(k as u32, v);
        assert_eq!(StatusKind::from_u32(v), Some(k));
    }
    assert_eq!(StatusKind::from_u32(0), None);
    for (k, v) in [
        (SolverKind::Ns, 1),
        (SolverKind::Dpd, 2),
        (SolverKind::Md, 3),
    ] {
        assert_eq!(k.to_u32(), v);
        assert_eq!(SolverKind::from_u32(v), Some(k));
    }
    assert_eq!(SolverKind::from_u32(0), None);
    assert_eq!(FLAG_ACCUMULATE, 1);
    assert_eq!(INNER_BASE, 4);
}

#[test]
fn names_hash_and_limits() {
    assert_eq!(service_name("1a2b", "md", "cmd"), "td/1a2b/md/cmd");
    assert_eq!(
        service_name("1a2b", "coupler", "wake"),
        "td/1a2b/coupler/wake"
    );
    assert_eq!(run_prefix("1a2b"), "td_1a2b_");
    // FNV-1a 64 of the run id: offset basis and prime as in the document
    assert_eq!(run_hash(""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(run_hash("a"), 0xaf63_dc4c_8601_ec8c);
    assert_eq!(proto::serve::HEARTBEAT.as_millis(), 400);
    assert_eq!(
        (
            proto::serve::EXIT_SOLVER_ERROR,
            proto::serve::EXIT_USAGE,
            proto::serve::EXIT_ORPHANED
        ),
        (1, 2, 3)
    );
    assert_eq!(proto::checkpoint::DIR, "checkpoint");
    assert_eq!(
        proto::checkpoint::region_file(std::path::Path::new("RUN"), "md", 7),
        std::path::Path::new("RUN/checkpoint/md-7.state")
    );
}

#[test]
fn status_text_is_cut_on_a_character_boundary() {
    // 239 ASCII bytes then a 2-byte character: the character does not fit and is left out
    let text = format!("{}é", "a".repeat(239));
    let s = Status::new(StatusKind::Error, 9, &text);
    assert_eq!(s.text_len, 239);
    assert_eq!(s.text(), "a".repeat(239));
    assert_eq!((s.kind, s.seq, s.solver), (StatusKind::Error as u32, 9, 0));
}

/// The content hash exactly as docs/protocol.md §6 writes it.
fn documented_hash(bytes: &[u8]) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z ^= z >> 30;
        z = z.wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z ^= z >> 27;
        z = z.wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    let mut h = 0x9e37_79b9_7f4a_7c15u64 ^ bytes.len() as u64;
    let full = bytes.len() / 8 * 8;
    for w in bytes[..full].chunks(8) {
        let w = u64::from_le_bytes(w.try_into().expect("8 bytes"));
        h = mix(h ^ w).wrapping_add(0x9e37_79b9_7f4a_7c15);
    }
    let r = bytes.len() - full;
    let mut last = [0u8; 8];
    last[..r].copy_from_slice(&bytes[full..]);
    mix(h ^ u64::from_le_bytes(last) ^ ((r as u64) << 56))
}

#[test]
fn checkpoint_state_file_layout() {
    use proto::checkpoint::{content_hash, save_region, RegionHeader, FORMAT_VERSION};
    let dir = std::env::temp_dir().join(format!("td-layout-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let header = RegionHeader {
        format: FORMAT_VERSION,
        region: "md".into(),
        iteration: 7,
        steps: 700,
        compute_s: 1.5,
        solver: "xyz".into(),
    };
    let body = [9u8, 8, 7, 6, 5];
    let path = save_region(&dir, &header, &body).expect("write the state file");
    let raw = std::fs::read(&path).expect("read it back");
    let _ = std::fs::remove_dir_all(&dir);
    // header: format u32, region (u64 length + bytes), iteration, steps, compute_s, solver
    let mut want = Vec::new();
    want.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    want.extend_from_slice(&2u64.to_le_bytes());
    want.extend_from_slice(b"md");
    want.extend_from_slice(&7u64.to_le_bytes());
    want.extend_from_slice(&700u64.to_le_bytes());
    want.extend_from_slice(&1.5f64.to_le_bytes());
    want.extend_from_slice(&3u64.to_le_bytes());
    want.extend_from_slice(b"xyz");
    want.extend_from_slice(&body);
    let n = want.len();
    assert_eq!(
        &raw[..n],
        &want[..],
        "content: header then the solver's state"
    );
    assert_eq!(raw.len(), n + 24, "a 24-byte trailer");
    assert_eq!(&raw[n..n + 8], b"tdckpt\x00\x01");
    assert_eq!(&raw[n + 8..n + 16], &(n as u64).to_le_bytes());
    assert_eq!(&raw[n + 16..], &documented_hash(&want).to_le_bytes());
    // the documented hash is the implementation's for every remainder length
    for len in 0..20 {
        let b: Vec<u8> = (0..len as u8).map(|i| i.wrapping_mul(37)).collect();
        assert_eq!(documented_hash(&b), content_hash(&b), "length {len}");
    }
}
