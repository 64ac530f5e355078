//! The shape of `src/` as ARCHITECTURE.md states it: no file over 500
//! lines, no function over 80, no import circle between files, measured by
//! `scripts/architecture.py --check` (standard Python, no packages).

use std::process::Command;

#[test]
fn the_tree_keeps_its_limits() {
    let root = env!("CARGO_MANIFEST_DIR");
    let python = std::env::var("MARCOPOLO_PYTHON").unwrap_or_else(|_| "python3".into());
    let out = Command::new(python)
        .arg(format!("{root}/scripts/architecture.py"))
        .arg("--check")
        .output()
        .expect("python3 runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.starts_with("src/: "), "{text}");
}

#[test]
fn a_circle_a_long_function_and_a_long_file_are_named() {
    let tree = tempfile::tempdir().unwrap();
    let src = tree.path().join("src");
    std::fs::create_dir_all(src.join("a")).unwrap();
    std::fs::write(src.join("lib.rs"), "mod a;\n").unwrap();
    std::fs::write(src.join("a/mod.rs"), "mod b;\nmod c;\n").unwrap();
    std::fs::write(src.join("a/b.rs"), "use super::c::C;\npub struct B;\n").unwrap();
    let body = "    let _ = 1;\n".repeat(90);
    let long = format!("use super::b::B;\npub struct C;\nfn long() {{\n{body}}}\n");
    std::fs::write(
        src.join("a/c.rs"),
        format!("{long}{}", "// filler\n".repeat(420)),
    )
    .unwrap();
    let out = Command::new("python3")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/architecture.py"
        ))
        .args(["--check", "--src"])
        .arg(&src)
        .output()
        .expect("python3 runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.contains("import circle: src/a/b.rs, src/a/c.rs"),
        "{text}"
    );
    assert!(
        text.contains("function over 80 lines: src/a/c.rs:3 long (92)"),
        "{text}"
    );
    assert!(text.contains("file over 500 lines: src/a/c.rs"), "{text}");
}
