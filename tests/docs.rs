//! The user docs cannot go stale: every `console` block in `docs/` and the
//! READMEs runs, and its output is checked; the README stays short; no user
//! doc names an issue, a commit or "this machine"; links within the book
//! point at headings that exist.
//!
//! A runnable block is fenced as ` ```console ` (` ```console,gpu ` when it
//! needs a GPU adapter, ` ```console,ignore ` to show without running). Lines
//! starting `$ ` are commands; the lines after one, up to the next, are its
//! expected output (stdout and stderr together), matched by snapbox: `[..]`
//! is any text within a line, `...` on a line of its own any lines. An
//! expected output whose first line is `? N` means the command exits with N;
//! otherwise it must exit 0. A page is a walkthrough: all its blocks run in
//! order in one bash, in a fresh directory holding links to the checkout's
//! `scenarios/`, `clients/` and `proto/`, with this build's `marcopolo`
//! first on PATH; whatever a page starts in the background (a server) is
//! stopped when the page ends.

use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// One command of a block and what it must print.
struct Step {
    line: usize,
    command: String,
    expected: Vec<String>,
}

/// One fenced ` ```console ` block.
struct Block {
    file: PathBuf,
    line: usize,
    gpu: bool,
    steps: Vec<Step>,
}

/// The Markdown files users read: README.md, the Python package's README
/// (its page on the Package Index) and everything under docs/.
fn user_docs() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for path in entries {
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "md") {
                out.push(path);
            }
        }
    }
    let mut files = vec![
        Path::new(ROOT).join("README.md"),
        Path::new(ROOT).join("clients/python/README.md"),
    ];
    walk(&Path::new(ROOT).join("docs"), &mut files);
    files
}

/// The fenced blocks of a Markdown text: (line of the fence, info string, body lines).
fn fenced(text: &str) -> Vec<(usize, String, Vec<String>)> {
    let mut blocks = Vec::new();
    let mut open: Option<(usize, String, Vec<String>)> = None;
    for (i, line) in text.lines().enumerate() {
        match (&mut open, line.strip_prefix("```")) {
            (None, Some(info)) => open = Some((i + 1, info.trim().to_string(), Vec::new())),
            (Some(_), Some(rest)) if rest.trim().is_empty() => blocks.push(open.take().unwrap()),
            (Some((_, _, body)), _) => body.push(line.to_string()),
            (None, None) => {}
        }
    }
    assert!(open.is_none(), "an unclosed code fence");
    blocks
}

/// The runnable blocks of one file.
fn console_blocks(file: &Path) -> Vec<Block> {
    let text = std::fs::read_to_string(file).unwrap();
    let mut out = Vec::new();
    for (line, info, body) in fenced(&text) {
        let mut tags = info.split(',').map(str::trim);
        if tags.next() != Some("console") {
            continue;
        }
        let tags: Vec<&str> = tags.collect();
        if tags.contains(&"ignore") {
            continue;
        }
        let mut steps: Vec<Step> = Vec::new();
        for (i, l) in body.iter().enumerate() {
            if let Some(command) = l.strip_prefix("$ ") {
                steps.push(Step {
                    line: line + 1 + i,
                    command: command.to_string(),
                    expected: Vec::new(),
                });
            } else {
                let step = steps.last_mut().unwrap_or_else(|| {
                    panic!(
                        "{}:{}: a console block must start with a `$ ` command",
                        file.display(),
                        line
                    )
                });
                step.expected.push(l.clone());
            }
        }
        out.push(Block {
            file: file.to_path_buf(),
            line,
            gpu: tags.contains(&"gpu"),
            steps,
        });
    }
    out
}

/// Separates the commands' outputs in the block's one stream.
const MARK: &str = "\u{1f}marcopolo-docs-exit ";

/// Runs the steps of one page's blocks in order; returns the failures, each
/// naming the file and line.
fn run(file: &Path, steps: &[&Step]) -> Vec<String> {
    let dir = tempfile::tempdir().unwrap();
    for link in ["scenarios", "clients", "proto"] {
        std::os::unix::fs::symlink(Path::new(ROOT).join(link), dir.path().join(link)).unwrap();
    }
    let mut script = String::from("exec 2>&1\ntrap 'kill $(jobs -p) 2>/dev/null; wait' EXIT\n");
    for step in steps {
        script.push_str(&format!("{}\nprintf '{MARK}%d\\n' $?\n", step.command));
    }
    let bin = Path::new(env!("CARGO_BIN_EXE_marcopolo"));
    let path = format!(
        "{}:{}",
        bin.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let runtime = tempfile::tempdir().unwrap();
    let out = Command::new("bash")
        .arg("-c")
        .arg(&script)
        .current_dir(dir.path())
        .env("PATH", path)
        .env("XDG_RUNTIME_DIR", runtime.path())
        .env("NO_COLOR", "1")
        .output()
        .expect("bash runs");
    let stream = String::from_utf8_lossy(&out.stdout).into_owned();
    let mut pieces = stream.split(MARK);
    let mut failures = Vec::new();
    let mut output = pieces.next().unwrap_or_default().to_string();
    for step in steps {
        let at = format!("{}:{}", file.display(), step.line);
        let Some(rest) = pieces.next() else {
            failures.push(format!("{at}: `{}` did not finish", step.command));
            break;
        };
        let (code, next) = rest.split_once('\n').unwrap_or((rest, ""));
        let code: i32 = code.trim().parse().unwrap();
        let (want_code, expected) = match step.expected.first().and_then(|l| l.strip_prefix("? ")) {
            Some(n) => (n.trim().parse::<i32>().unwrap(), &step.expected[1..]),
            None => (0, &step.expected[..]),
        };
        if code != want_code {
            failures.push(format!(
                "{at}: `{}` exited {code}, the docs say {want_code}; it printed:\n{output}",
                step.command
            ));
        }
        let expected = expected.join("\n");
        let checked = snapbox::Assert::new()
            .palette(snapbox::report::Palette::plain())
            .try_eq(
                Some(&at),
                snapbox::Data::text(output.trim_end().to_string()),
                snapbox::Data::text(expected.trim_end().to_string()),
            );
        if let Err(e) = checked {
            failures.push(format!(
                "{at}: `{}` printed other than the docs say:\n{e}",
                step.command
            ));
        }
        output = next.to_string();
    }
    failures
}

/// Whether GPU blocks can run here; panics when they must and cannot.
fn gpu_present() -> bool {
    if !marcopolo::fields::gpu::adapters().is_empty() {
        return true;
    }
    if std::env::var("MARCOPOLO_REQUIRE_GPU").as_deref() == Ok("1") {
        panic!("MARCOPOLO_REQUIRE_GPU=1 but wgpu sees no adapter for the docs' gpu blocks");
    }
    false
}

#[test]
fn every_console_block_in_the_docs_runs_and_prints_what_it_shows() {
    let blocks: Vec<Block> = user_docs().iter().flat_map(|f| console_blocks(f)).collect();
    let gpu = gpu_present();
    let (mut ran, mut failures) = (0, Vec::new());
    for file in user_docs() {
        let blocks: Vec<&Block> = blocks.iter().filter(|b| b.file == file).collect();
        let mut steps = Vec::new();
        for block in blocks {
            if block.gpu && !gpu {
                eprintln!(
                    "SKIPPED: {}:{} needs a GPU adapter; set MARCOPOLO_REQUIRE_GPU=1 to make this a failure",
                    block.file.display(),
                    block.line
                );
                continue;
            }
            steps.extend(&block.steps);
            ran += 1;
        }
        if !steps.is_empty() {
            failures.extend(run(&file, &steps));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    // The guides hold a dozen or more; a parser that found none would pass
    // every doc unread.
    assert!(ran >= 10, "only {ran} console blocks ran");
}

#[test]
fn the_runner_catches_wrong_output_and_wrong_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let page = |name: &str, text: &str| -> Vec<String> {
        let doc = dir.path().join(name);
        std::fs::write(&doc, text).unwrap();
        let blocks = console_blocks(&doc);
        let steps: Vec<&Step> = blocks.iter().flat_map(|b| &b.steps).collect();
        run(&doc, &steps)
    };
    // Right output, a stated exit code, wildcards, and a file one block
    // writes that the next reads.
    let good = page(
        "good.md",
        "```console\n$ echo hello\nhello\n$ sh -c 'echo x; exit 3'\n? 3\nx\n```\n\
         text\n```console,ignore\n$ never run\nnothing\n```\n\
         ```console\n$ printf 'a\\nb\\nc\\n' > f; cat f\na\n...\nc\n$ echo hello there\nhel[..]\n```\n",
    );
    assert!(good.is_empty(), "{good:?}");
    let bad = page("bad.md", "```console\n$ false\n$ echo late\nearly\n```\n");
    assert_eq!(bad.len(), 2, "{bad:?}");
    assert!(
        bad[0].contains("bad.md:2: `false` exited 1, the docs say 0"),
        "{bad:?}"
    );
    assert!(
        bad[1].contains("bad.md:3: `echo late` printed other than"),
        "{bad:?}"
    );
}

#[test]
fn the_readme_stays_short_and_names_the_two_commands() {
    let readme = std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap();
    let lines = readme.lines().count();
    assert!(
        lines < 200,
        "README.md has {lines} lines; its detail belongs in docs/"
    );
    for command in ["marcopolo sim scenarios/figure2.toml", "cargo test"] {
        assert!(readme.contains(command), "the README lacks `{command}`");
    }
}

#[test]
fn no_user_doc_names_an_issue_a_commit_or_this_machine() {
    let mut found = Vec::new();
    for file in user_docs() {
        let text = std::fs::read_to_string(&file).unwrap();
        for (i, line) in text.lines().enumerate() {
            let at = format!("{}:{}", file.display(), i + 1);
            let lower = line.to_lowercase();
            if lower.contains("this machine") || lower.contains("this project's") {
                found.push(format!("{at}: {line}"));
            }
            if names_an_issue(line) {
                found.push(format!("{at}: an issue: {line}"));
            }
            for word in commit_words(line) {
                found.push(format!("{at}: a commit? {word}: {line}"));
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn the_history_detectors_find_what_they_look_for() {
    assert!(names_an_issue("the GPU host side (issue 14 §3), before"));
    assert!(names_an_issue("see #123"));
    assert!(!names_an_issue("an issue with the shape"));
    assert!(!names_an_issue("## Heading"));
    assert_eq!(commit_words("before (`f6c8f34`) floats"), ["f6c8f34"]);
    assert!(commit_words("hash fnv1a64:0123456789abcdef and 1048576 cells").is_empty());
}

#[test]
fn links_in_the_docs_point_at_files_and_headings_that_exist() {
    let mut broken = Vec::new();
    for file in user_docs() {
        let text = std::fs::read_to_string(&file).unwrap();
        for (target, fragment) in links(&text) {
            let target = match target.as_str() {
                "" => file.clone(),
                t => file.parent().unwrap().join(t),
            };
            let Ok(body) = std::fs::read_to_string(&target) else {
                broken.push(format!(
                    "{}: {} does not exist",
                    file.display(),
                    target.display()
                ));
                continue;
            };
            if let Some(fragment) = fragment {
                if !body
                    .lines()
                    .filter_map(heading)
                    .any(|h| slug(&h) == fragment)
                {
                    broken.push(format!(
                        "{}: no heading #{fragment} in {}",
                        file.display(),
                        target.display()
                    ));
                }
            }
        }
    }
    assert!(broken.is_empty(), "{}", broken.join("\n"));
}

/// The relative `.md` links of a text, as (path, fragment).
fn links(text: &str) -> Vec<(String, Option<String>)> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(at) = rest.find("](") {
        rest = &rest[at + 2..];
        let Some(end) = rest.find(')') else { break };
        let link = &rest[..end];
        if link.contains("://") || link.starts_with("mailto:") {
            continue;
        }
        let (path, fragment) = match link.split_once('#') {
            Some((p, f)) => (p, Some(f.to_string())),
            None => (link, None),
        };
        if path.is_empty() || path.ends_with(".md") {
            out.push((path.to_string(), fragment));
        }
    }
    out
}

/// The text of a Markdown heading line.
fn heading(line: &str) -> Option<String> {
    let t = line.trim_start_matches('#');
    (t.len() < line.len() && t.starts_with(' ')).then(|| t.trim().to_string())
}

/// mdBook's anchor of a heading: lower case, letters, digits, `-` and `_`
/// kept, spaces to `-`, everything else dropped.
fn slug(heading: &str) -> String {
    heading
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c.to_ascii_lowercase()),
            _ => None,
        })
        .collect::<String>()
        .to_lowercase()
}

/// Whether a line names an issue: "issue 14", "issues 3 and 4", "issue §2",
/// "#123" (but not an HTML entity such as `&#123;`).
fn names_an_issue(line: &str) -> bool {
    let lower = line.to_lowercase();
    let words: Vec<&str> = lower.split_whitespace().collect();
    let by_word = words.windows(2).any(|w| {
        let word = w[0].trim_matches(|c: char| !c.is_alphanumeric());
        (word == "issue" || word == "issues")
            && (w[1]
                .trim_start_matches('#')
                .starts_with(|c: char| c.is_ascii_digit())
                || w[1].starts_with('§'))
    });
    let by_hash = lower.match_indices('#').any(|(i, _)| {
        let digits = lower[i + 1..]
            .chars()
            .take_while(char::is_ascii_digit)
            .count();
        digits >= 2 && !lower[..i].ends_with('&')
    });
    by_word || by_hash
}

/// Words that read as commit hashes: 7 to 40 lower-case hex digits with both
/// a digit and a letter, except the `fnv1a64:` scenario hashes the docs show.
fn commit_words(line: &str) -> Vec<&str> {
    line.split(|c: char| !c.is_ascii_alphanumeric() && c != ':')
        .filter(|w| !w.starts_with("fnv1a64:"))
        .filter(|w| {
            (7..=40).contains(&w.len())
                && w.chars()
                    .all(|c| c.is_ascii_digit() || ('a'..='f').contains(&c))
                && w.chars().any(|c| c.is_ascii_digit())
                && w.chars().any(|c| c.is_ascii_alphabetic())
        })
        .collect()
}
