//! The real Slurm round trip (tests/slurm/roundtrip.sh). CI sets ROTORSWEEP_REQUIRE_SLURM=1:
//! then it runs and must pass; elsewhere it runs when this is root with Slurm installed.

use std::process::Command;

#[test]
fn real_slurm_round_trip() {
    let required = std::env::var("ROTORSWEEP_REQUIRE_SLURM").is_ok_and(|v| v == "1");
    let root = Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| o.stdout.starts_with(b"0"));
    let slurm = Command::new("sh")
        .args([
            "-c",
            "command -v sbatch && command -v slurmctld && command -v munged",
        ])
        .output()
        .is_ok_and(|o| o.status.success());
    if !(root && slurm) {
        assert!(
            !required,
            "ROTORSWEEP_REQUIRE_SLURM=1 but root {root}, Slurm installed {slurm}"
        );
        eprintln!("Slurm round trip skipped: needs root and slurm-wlm + munge");
        return;
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/slurm/roundtrip.sh");
    let o = Command::new("bash")
        .args([script, env!("CARGO_BIN_EXE_rotorsweep")])
        .output()
        .expect("bash runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "Slurm round trip failed:\n{text}");
    assert!(text.contains("merged output identical"), "{text}");
}
