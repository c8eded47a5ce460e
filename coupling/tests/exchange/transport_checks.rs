//! Start-up checks of the transport that need no peer: the /dev/shm capacity check refuses a
//! channel that could not fit (instead of the SIGBUS a too-small /dev/shm gives on first write),
//! and bad run names are refused with the name shown.

use coupling::transport::{shm_free_bytes, shm_needed_bytes, Channel, ChannelConfig};
use coupling::{CouplingError, Side};
use std::time::Duration;

fn cfg(run: &str, words: usize) -> ChannelConfig {
    ChannelConfig {
        run: run.into(),
        side: Side::Dem,
        max_send_len: words,
        max_recv_len: words,
        peer_timeout: Duration::from_secs(1),
        connect_timeout: Duration::from_millis(100),
    }
}

#[test]
fn too_small_dev_shm_is_a_clear_error() {
    let _serial = crate::serial();
    let free = shm_free_bytes().unwrap();
    // A payload of `free` words (8 free bytes each) needs 3 * 2 * 8 = 48 times the free space.
    let words = free as usize;
    assert!(shm_needed_bytes(words, words) > free);
    let e = Channel::open(&cfg(&format!("shm{}", std::process::id()), words)).unwrap_err();
    match &e {
        CouplingError::SharedMemoryTooSmall { available, needed } => {
            assert!(*needed > *available);
        }
        other => panic!("expected SharedMemoryTooSmall, got {other}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("/dev/shm") && msg.contains("bytes free"),
        "{msg}"
    );
}

#[test]
fn needed_bytes_are_three_payloads_per_direction() {
    let _serial = crate::serial();
    // 3 samples of 8-byte words per direction plus 1 MiB of management.
    assert_eq!(shm_needed_bytes(1000, 500), 3 * 8 * 1500 + (1 << 20));
}

#[test]
fn bad_run_names_are_refused() {
    let _serial = crate::serial();
    for bad in ["", "has space", "slash/name", &"x".repeat(65)] {
        let e = Channel::open(&cfg(bad, 10)).unwrap_err().to_string();
        assert!(e.contains("run name"), "{bad}: {e}");
    }
}

#[test]
fn missing_peer_is_reported_after_the_connect_timeout() {
    let _serial = crate::serial();
    let run = format!("lonely{}", std::process::id());
    let e = Channel::open(&cfg(&run, 10)).unwrap_err().to_string();
    assert!(
        e.contains("peer 'fluid'") && e.contains("never connected"),
        "{e}"
    );
}

#[test]
fn each_channel_preallocates_three_payloads() {
    let _serial = crate::serial();
    // Open both ends (threads with their own nodes) with odd payload sizes, then find their data
    // segments in /dev/shm: 3 samples (buffer 1 + borrowed 1 + loaned 1) of the payload each,
    // plus at most 4 KiB of headers, instead of iceoryx2's default ~34 samples.
    let run = format!("qos{}", std::process::id());
    let (dem_len, fluid_len) = (1_234_567usize, 2_345_679usize);
    let (tx, rx) = std::sync::mpsc::channel::<()>();
    let run2 = run.clone();
    let dem = std::thread::spawn(move || {
        let mut c = cfg(&run2, dem_len);
        c.max_recv_len = fluid_len;
        c.connect_timeout = Duration::from_secs(20);
        let ch = Channel::open(&c).unwrap();
        rx.recv().unwrap();
        drop(ch);
    });
    let mut c = cfg(&run, fluid_len);
    c.side = Side::Fluid;
    c.max_recv_len = dem_len;
    c.connect_timeout = Duration::from_secs(20);
    let ch = Channel::open(&c).unwrap();
    let sizes: Vec<u64> = std::fs::read_dir("/dev/shm")
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".data"))
        .filter_map(|e| e.metadata().ok().map(|m| m.len()))
        .collect();
    tx.send(()).unwrap();
    dem.join().unwrap();
    drop(ch);
    for len in [dem_len, fluid_len] {
        let three = 3 * 8 * len as u64;
        assert!(
            sizes.iter().any(|&s| s >= three && s <= three + 4096),
            "no data segment of 3 x {len} words in {sizes:?}"
        );
        for k in 4..=40u64 {
            let kp = k * 8 * len as u64;
            assert!(
                !sizes.iter().any(|&s| s >= kp && s <= kp + 4096),
                "a segment of {k} payloads of {len} words exists: {sizes:?}"
            );
        }
    }
}
