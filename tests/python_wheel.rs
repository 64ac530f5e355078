//! The Python package as a user installs it: a wheel built from
//! `clients/python` carrying this build's binary (`MARCOPOLO_BINARY`),
//! installed in a fresh virtual environment (no system site-packages, a
//! `PATH` of the venv and the system's folders only, no `MARCOPOLO_BIN`),
//! where the `marcopolo` command runs a game and `World.from_scenario` and
//! `Client()` work with no server started by hand. A wheel built with
//! `MARCOPOLO_BINARY=none` is the pure-Python client: no binary, no command.
//!
//! Building needs pip and the Package Index (setuptools and grpcio-tools for
//! the build, grpcio, protobuf and NumPy for the install); the test is in
//! the Python group: without the package's test extra installed it says it
//! skipped, and MARCOPOLO_REQUIRE_PYTHON=1 (set by CI) makes that a failure.

mod python_common;

use python_common::{imports, python, ready_or_skipped};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// What building and installing the wheel needs of the interpreter: pip,
/// venv with ensurepip, and the package's test extra (a machine set up for
/// the Python tests, with the Package Index at hand).
const MODULES: &str = "pip, venv, ensurepip, marcopolo, pytest";

fn run(command: &mut Command) -> Output {
    let shown = format!("{command:?}");
    let out = command.output().unwrap_or_else(|e| panic!("{shown}: {e}"));
    assert!(
        out.status.success(),
        "{shown} failed ({}):\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// `pip wheel` of clients/python with `MARCOPOLO_BINARY=binary` into `out`;
/// the one wheel it wrote.
fn build_wheel(python: &str, binary: &str, out: &Path) -> PathBuf {
    let package = Path::new(env!("CARGO_MANIFEST_DIR")).join("clients/python");
    run(Command::new(python)
        .args(["-m", "pip", "wheel", "--no-deps", "--quiet"])
        .args(["--disable-pip-version-check", "-w"])
        .arg(out)
        .arg(&package)
        .env("MARCOPOLO_BINARY", binary));
    let wheels: Vec<PathBuf> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "whl"))
        .collect();
    assert_eq!(wheels.len(), 1, "{wheels:?}");
    wheels.into_iter().next().unwrap()
}

/// The wheel's member names and its entry_points.txt (empty when none).
fn wheel_contents(python: &str, wheel: &Path) -> (Vec<String>, String) {
    let script = "import sys, zipfile\n\
                  z = zipfile.ZipFile(sys.argv[1])\n\
                  names = z.namelist()\n\
                  print('\\n'.join(names))\n\
                  eps = [n for n in names if n.endswith('.dist-info/entry_points.txt')]\n\
                  print('--- entry points')\n\
                  print(z.read(eps[0]).decode() if eps else '')\n";
    let out = run(Command::new(python).args(["-c", script]).arg(wheel));
    let text = String::from_utf8(out.stdout).unwrap();
    let (names, entry_points) = text.split_once("--- entry points\n").unwrap();
    (
        names.lines().map(str::to_string).collect(),
        entry_points.to_string(),
    )
}

/// A command in the venv with nothing of this build around it: PATH is
/// the venv's bin and the system's folders, MARCOPOLO_BIN unset.
fn in_venv(venv: &Path, program: &str, cwd: &Path) -> Command {
    let bin = venv.join("bin");
    let mut command = Command::new(bin.join(program));
    command
        .current_dir(cwd)
        .env_remove("MARCOPOLO_BIN")
        .env_remove("PYTHONPATH")
        .env_remove("PYTHONHOME")
        .env("PATH", format!("{}:/usr/bin:/bin", bin.display()))
        .env("VIRTUAL_ENV", venv)
        .env("MPLBACKEND", "Agg");
    command
}

fn without_timing(mut summary: serde_json::Value) -> serde_json::Value {
    let object = summary.as_object_mut().expect("a summary object");
    object.remove("wall_s");
    object.remove("real_time_factor");
    summary
}

#[test]
fn the_wheel_installs_in_a_clean_venv_and_runs_without_a_server_started_by_hand() {
    let python = python();
    if !ready_or_skipped(imports(&python, MODULES)) {
        return;
    }
    let binary = env!("CARGO_BIN_EXE_marcopolo");
    let tmp = tempfile::tempdir().unwrap();
    let work = tmp.path().join("work");
    std::fs::create_dir(&work).unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/figure2.toml"),
        work.join("figure2.toml"),
    )
    .unwrap();

    // The wheel with the binary: for this platform, with the command.
    let wheel = build_wheel(&python, binary, &tmp.path().join("with"));
    let name = wheel.file_name().unwrap().to_string_lossy().to_string();
    assert!(
        name.starts_with("marcopolo_tracking-") && name.contains("-py3-none-"),
        "{name}"
    );
    assert!(
        !name.ends_with("-any.whl"),
        "a wheel with a binary is for one platform: {name}"
    );
    let (names, entry_points) = wheel_contents(&python, &wheel);
    assert!(
        names.iter().any(|n| n == "marcopolo/_bin/marcopolo"),
        "{names:?}"
    );
    assert!(
        names.iter().any(|n| n == "_marcopolo_launcher.py"),
        "{names:?}"
    );
    assert!(
        entry_points.contains("marcopolo = _marcopolo_launcher:main"),
        "{entry_points}"
    );

    // A fresh venv, the wheel and its dependencies from the Package Index.
    let venv = tmp.path().join("venv");
    run(Command::new(&python).args(["-m", "venv"]).arg(&venv));
    run(in_venv(&venv, "python", &work)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
        ])
        .arg(&wheel));

    // `marcopolo` on the venv's PATH is the wheel's, and plays sim's game.
    let which = run(in_venv(&venv, "python", &work)
        .args(["-c", "import shutil; print(shutil.which('marcopolo'))"]));
    assert_eq!(
        String::from_utf8_lossy(&which.stdout).trim(),
        venv.join("bin/marcopolo").to_str().unwrap()
    );
    let args = ["sim", "figure2.toml", "--seed", "3", "--json"];
    let from_wheel = run(in_venv(&venv, "marcopolo", &work).args(args));
    let from_build = run(Command::new(binary).args(args).current_dir(&work));
    assert_eq!(
        without_timing(serde_json::from_slice(&from_wheel.stdout).unwrap()),
        without_timing(serde_json::from_slice(&from_build.stdout).unwrap()),
        "the wheel's command plays another game than this build"
    );
    let usage = in_venv(&venv, "marcopolo", &work)
        .arg("--no-such-flag")
        .output()
        .unwrap();
    assert_eq!(
        usage.status.code(),
        Some(2),
        "the binary's exit status comes through"
    );

    // World.from_scenario and Client() with the bundled binary alone.
    let script = r#"
import json, os
import marcopolo
binary = marcopolo.find_binary()
world = marcopolo.World.from_scenario("figure2.toml")
with marcopolo.Client(timeout=120) as client:
    fields = client.compute_fields(world, gain=True)
    print(json.dumps({
        "binary": str(binary),
        "package": os.path.dirname(marcopolo.__file__),
        "local": client.local is not None and client.local.running,
        "pid": client.local.process.pid,
        "gain": list(fields.gain.shape),
        "backend": fields.backend,
    }))
"#;
    let out = run(in_venv(&venv, "python", &work).args(["-c", script]));
    let reply: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)));
    let package = reply["package"].as_str().unwrap();
    assert!(package.starts_with(venv.to_str().unwrap()), "{reply}");
    assert_eq!(
        reply["binary"].as_str().unwrap(),
        format!("{package}/_bin/marcopolo"),
        "{reply}"
    );
    assert_eq!(reply["local"], true, "{reply}");
    assert_eq!(reply["gain"], serde_json::json!([10, 75, 100]), "{reply}");
    assert_eq!(reply["backend"], "cpu", "{reply}");
    // The interpreter's exit stopped the local server.
    let pid = reply["pid"].as_i64().unwrap() as i32;
    let stopped = (0..100).any(|_| {
        let gone = unsafe { libc::kill(pid, 0) } != 0
            || std::fs::read_to_string(format!("/proc/{pid}/stat"))
                .map(|s| s.split_whitespace().nth(2) == Some("Z"))
                .unwrap_or(true);
        if !gone {
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        gone
    });
    assert!(stopped, "the local server {pid} outlived its interpreter");

    // Without the binary: a pure-Python wheel, and no command to shadow another.
    let wheel = build_wheel(&python, "none", &tmp.path().join("without"));
    let name = wheel.file_name().unwrap().to_string_lossy().to_string();
    assert!(name.ends_with("-py3-none-any.whl"), "{name}");
    let (names, entry_points) = wheel_contents(&python, &wheel);
    assert!(!names.iter().any(|n| n.contains("_bin/")), "{names:?}");
    assert!(!entry_points.contains("marcopolo ="), "{entry_points}");
}
