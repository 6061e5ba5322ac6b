//! `raypick render`: the pictures it writes.

use std::process::Command;

fn raypick(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_raypick"))
        .args(args)
        .output()
        .expect("runs")
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

#[test]
fn render_writes_a_png_of_the_requested_size() {
    let dir = std::env::temp_dir().join(format!("raypick-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let one = dir.join("scene.png");
    let out = raypick(&[
        "render",
        "--size",
        "48,32",
        "--bump",
        "procedural",
        "--out",
        one.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(png_size(&std::fs::read(&one).unwrap()), (48, 32));
    // Figure 4: six panels, three across.
    let fig = dir.join("figure4.png");
    let out = raypick(&[
        "render",
        "--figure4",
        "--size",
        "40,30",
        "--out",
        fig.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(png_size(&std::fs::read(&fig).unwrap()), (120, 60));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn render_errors_are_one_line() {
    let bad = raypick(&["render", "--bump", "wavy"]);
    assert_eq!(bad.status.code(), Some(2));
    let missing = raypick(&["render", "--size", "8,8", "--out", "/nonexistent-dir/x.png"]);
    assert_eq!(missing.status.code(), Some(1));
    let err = String::from_utf8_lossy(&missing.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("/nonexistent-dir/x.png"), "{err}");
}
