//! Rust-to-C++ round trip through the C ABI: `tests/cpp/fluid_peer.cpp` is compiled with g++
//! against `include/coupling.h` and `libcoupling_c.so`, then runs as the fluid side against the
//! `coupling_peer` DEM process (a binary of the `coupling` package). Both check every value they
//! receive against the exact patterns of `coupling::selftest` (re-implemented in the C++ file),
//! and the C++ side also checks that the library installed no signal handlers and restored its
//! FP trap mask.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The workspace's target folder (this test runs from target/<profile>/deps).
fn target_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.ancestors().nth(3).unwrap().to_path_buf()
}

/// Builds the C ABI library and the DEM peer with cargo (release, the workspace's Cargo.lock)
/// once per test binary, the way scripts/setup_openfoam.sh builds the library, and returns
/// target/release. A test binary of another package cannot name them otherwise: cargo gives
/// `CARGO_BIN_EXE_*` only for the package's own binaries.
fn built() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let target = target_dir();
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let st = Command::new(cargo)
            .args([
                "build",
                "--release",
                "-q",
                "-p",
                "coupling_c",
                "-p",
                "coupling",
            ])
            .args(["--lib", "--bin", "coupling_peer", "--target-dir"])
            .arg(&target)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .status()
            .expect("run cargo");
        assert!(
            st.success(),
            "cargo build of coupling_c and coupling_peer failed"
        );
        let dir = target.join("release");
        for f in ["libcoupling_c.so", "coupling_peer"] {
            assert!(dir.join(f).is_file(), "{f} not in {}", dir.display());
        }
        dir
    })
}

/// The DEM peer process.
fn peer() -> PathBuf {
    built().join("coupling_peer")
}

fn compile_cpp(tag: &str) -> PathBuf {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    // One executable per test: tests run in parallel threads and must not overwrite a binary
    // another test is starting.
    let out =
        std::env::temp_dir().join(format!("coupling_fluid_peer_{}_{tag}", std::process::id()));
    let lib = built();
    let st = Command::new("g++")
        .args(["-std=c++17", "-O2", "-Wall", "-Werror"])
        .arg(crate_dir.join("tests/cpp/fluid_peer.cpp"))
        .arg("-I")
        .arg(crate_dir.join("include"))
        .arg("-L")
        .arg(lib)
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .arg("-lcoupling_c")
        .arg("-o")
        .arg(&out)
        .status()
        .expect("run g++");
    assert!(st.success(), "g++ failed");
    out
}

#[test]
fn rust_dem_to_cpp_fluid_round_trip_element_by_element() {
    let exe = compile_cpp("rt");
    let run = format!("t{}-cpp", std::process::id());
    let dem = Command::new(peer())
        .args(["--side", "dem", "--run", &run, "--counts", "16,12,9"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let cpp = Command::new(&exe)
        .args([&run, "16", "12", "9", "4"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let co = cpp.wait_with_output().unwrap();
    let dout = dem.wait_with_output().unwrap();
    assert!(start.elapsed() < Duration::from_secs(60));
    let ce = String::from_utf8_lossy(&co.stderr);
    let de = String::from_utf8_lossy(&dout.stderr);
    assert!(co.status.success(), "C++ fluid failed:\n{ce}\nDEM:\n{de}");
    assert!(dout.status.success(), "DEM failed:\n{de}\nC++:\n{ce}");
    assert!(
        ce.contains("done 4 steps, signals and FP environment untouched"),
        "{ce}"
    );
    assert!(de.contains("dem: done 4 steps"), "{de}");
    let _ = std::fs::remove_file(exe);
}

#[test]
fn cpp_fluid_reports_a_killed_dem() {
    let exe = compile_cpp("kill");
    let run = format!("t{}-cppkill", std::process::id());
    let mut dem = Command::new(peer())
        .args(["--side", "dem", "--run", &run, "--step-sleep-ms", "300"])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let cpp = Command::new(&exe)
        .args([&run, "4", "3", "2", "1000"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let _ = dem.kill();
    let killed = Instant::now();
    let co = cpp.wait_with_output().unwrap();
    let waited = killed.elapsed().as_secs_f64();
    let _ = dem.wait();
    let ce = String::from_utf8_lossy(&co.stderr);
    assert_eq!(co.status.code(), Some(1), "{ce}");
    assert!(waited < 5.0, "took {waited:.2} s");
    assert!(
        ce.contains("peer 'dem' is dead or not answering") && ce.contains("last completed step"),
        "{ce}"
    );
    let _ = std::fs::remove_file(exe);
}
