//! Where a command writes its files. One way everywhere: `--out FILE`,
//! repeatable, the file's extension choosing what goes into it (a trace,
//! a replay page, a picture, a chart, JSON); the older per-format flags
//! (`--trace`, `--view`, `--render`, `--png`, `--svg`) stay as aliases.
//! Every file written is announced by one `wrote FILE` line on stderr, so
//! that stdout stays the command's answer (its text or its JSON).

use anyhow::bail;
use std::path::{Path, PathBuf};

/// Says that `path` was written.
pub(crate) fn wrote(path: &Path) {
    eprintln!("wrote {}", path.display());
}

/// The lower-case extension of `path`, if any.
fn extension(path: &Path) -> Option<String> {
    path.extension().map(|e| e.to_string_lossy().to_lowercase())
}

/// Sorts `--out` files by their extension into the slots `kinds` names
/// (`(extension, slot)`), after the alias flags already filled some: a slot
/// asked for twice, or an extension `kinds` does not know, is an error
/// naming the files and what each extension means.
pub(crate) fn sort_outputs<const N: usize>(
    outs: &[PathBuf],
    kinds: &[(&str, usize)],
    names: [&str; N],
    slots: &mut [Option<PathBuf>; N],
) -> anyhow::Result<()> {
    for out in outs {
        let Some(&(_, slot)) = extension(out)
            .as_deref()
            .and_then(|e| kinds.iter().find(|(k, _)| *k == e))
        else {
            let known: Vec<String> = (kinds.iter())
                .map(|(e, slot)| format!(".{e} ({})", names[*slot]))
                .collect();
            bail!(
                "--out {}: unknown kind of file; the extension says what is written: {}",
                out.display(),
                known.join(", ")
            );
        };
        if let Some(before) = &slots[slot] {
            bail!(
                "--out {}: the {} is already written to {}",
                out.display(),
                names[slot],
                before.display()
            );
        }
        slots[slot] = Some(out.clone());
    }
    Ok(())
}

/// The charts and JSON of `report` and `compare`: every `--out` file and
/// the `--png`/`--svg` aliases, charts by their extension, `.json` the
/// table as JSON.
pub(crate) struct ChartOutputs {
    /// SVG or PNG files of the chart, by extension.
    pub(crate) charts: Vec<PathBuf>,
    /// Where the JSON goes, if to a file.
    pub(crate) json: Option<PathBuf>,
}

impl ChartOutputs {
    /// Sorts `outs` and the aliases.
    pub(crate) fn sort(
        outs: &[PathBuf],
        png: Option<&Path>,
        svg: Option<&Path>,
    ) -> anyhow::Result<ChartOutputs> {
        let mut sorted = ChartOutputs {
            charts: Vec::new(),
            json: None,
        };
        if let Some(p) = png {
            check(p, &["png", "svg"], "--png")?;
            sorted.charts.push(p.to_path_buf());
        }
        if let Some(p) = svg {
            check(p, &["svg"], "--svg")?;
            sorted.charts.push(p.to_path_buf());
        }
        for out in outs {
            match extension(out).as_deref() {
                Some("svg" | "png") => sorted.charts.push(out.clone()),
                Some("json") if sorted.json.is_none() => sorted.json = Some(out.clone()),
                Some("json") => bail!(
                    "--out {}: the JSON is already written elsewhere",
                    out.display()
                ),
                _ => bail!(
                    "--out {}: unknown kind of file; the extension says what is written: \
                     .svg or .png (the chart), .json (the table as JSON)",
                    out.display()
                ),
            }
        }
        Ok(sorted)
    }
}

/// `path` under flag `flag` ends in one of `extensions`.
fn check(path: &Path, extensions: &[&str], flag: &str) -> anyhow::Result<()> {
    if extension(path).is_some_and(|e| extensions.contains(&e.as_str())) {
        return Ok(());
    }
    let list: Vec<String> = extensions.iter().map(|e| format!(".{e}")).collect();
    bail!(
        "{flag} {}: the file must end in {}",
        path.display(),
        list.join(" or ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_go_by_extension_and_a_clash_or_an_unknown_one_is_named() {
        let kinds = [("jsonl", 0), ("html", 1), ("svg", 2), ("png", 2)];
        let names = ["trace", "replay page", "picture"];
        let mut slots: [Option<PathBuf>; 3] = [None, None, None];
        let outs = [PathBuf::from("a.jsonl"), PathBuf::from("b.PNG")];
        sort_outputs(&outs, &kinds, names, &mut slots).unwrap();
        assert_eq!(slots[0].as_deref(), Some(Path::new("a.jsonl")));
        assert_eq!(slots[2].as_deref(), Some(Path::new("b.PNG")));
        let clash = sort_outputs(&[PathBuf::from("c.svg")], &kinds, names, &mut slots);
        let message = clash.unwrap_err().to_string();
        assert!(
            message.contains("the picture is already written to b.PNG"),
            "{message}"
        );
        let unknown = sort_outputs(&[PathBuf::from("d.txt")], &kinds, names, &mut slots);
        let message = unknown.unwrap_err().to_string();
        assert!(
            message.contains(".jsonl (trace)") && message.contains("d.txt"),
            "{message}"
        );
    }

    #[test]
    fn charts_and_json_are_told_apart() {
        let outs = [PathBuf::from("x.svg"), PathBuf::from("t.json")];
        let sorted = ChartOutputs::sort(&outs, Some(Path::new("y.png")), None).unwrap();
        assert_eq!(
            sorted.charts,
            vec![PathBuf::from("y.png"), PathBuf::from("x.svg")]
        );
        assert_eq!(sorted.json, Some(PathBuf::from("t.json")));
        assert!(ChartOutputs::sort(&[], None, Some(Path::new("z.png"))).is_err());
        assert!(ChartOutputs::sort(&[PathBuf::from("z.csv")], None, None).is_err());
    }
}
