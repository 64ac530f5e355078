//! Where in a scenario file a problem is, and the parse errors said in a
//! user's words: a field path such as `sensors[0].radius` found in the TOML
//! text ([`locate`], so a validation error can name `file:line:column` as a
//! parse error does), an unknown key with the nearest known one
//! ("did you mean"), a type error as "expected an integer, found the string
//! "3"" rather than serde's `invalid type: string "3", expected i64`.
//!
//! Only text has lines: a gRPC snapshot's errors keep their field paths.

use super::error::ScenarioError;
use toml_edit::{Item, Value};

/// 1-based line and column of byte `offset` in `text`.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

/// One step of a field path: a key or an index.
enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

/// `sensors[0].radius` → sensors, 0, radius (`x` and `y` after a point
/// are its two numbers).
fn steps(field: &str) -> Vec<Step<'_>> {
    let mut out = Vec::new();
    for part in field.split('.') {
        let (key, mut rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        if !key.is_empty() {
            out.push(Step::Key(key));
        }
        while let Some((index, after)) = rest.split_once(']') {
            match index.parse() {
                Ok(i) => out.push(Step::Index(i)),
                Err(_) => return out,
            }
            rest = after.strip_prefix('[').unwrap_or(after);
        }
    }
    out
}

/// A place in the parsed document.
#[derive(Clone, Copy)]
enum Node<'a> {
    Table(&'a toml_edit::Table),
    Tables(&'a toml_edit::ArrayOfTables),
    Value(&'a Value),
}

impl<'a> Node<'a> {
    fn of(item: &'a Item) -> Option<Node<'a>> {
        match item {
            Item::Table(t) => Some(Node::Table(t)),
            Item::ArrayOfTables(a) => Some(Node::Tables(a)),
            Item::Value(v) => Some(Node::Value(v)),
            Item::None => None,
        }
    }

    fn child(self, step: Step<'_>) -> Option<Node<'a>> {
        match (self, step) {
            (Node::Table(t), Step::Key(k)) => t.get(k).and_then(Node::of),
            (Node::Tables(a), Step::Index(i)) => a.get(i).map(Node::Table),
            (Node::Value(v), step) => step_value(v, step).map(Node::Value),
            _ => None,
        }
    }

    fn span(self) -> Option<std::ops::Range<usize>> {
        match self {
            Node::Table(t) => t.span(),
            Node::Tables(a) => a.span(),
            Node::Value(v) => v.span(),
        }
    }
}

/// The line and column of `field` (a scenario error's path, in the file's
/// words) in the scenario `text`: of the deepest part of the path the text
/// holds (a key the file leaves out is found at its table). `None` when the
/// text does not parse or holds none of it.
pub fn locate(text: &str, field: &str) -> Option<(usize, usize)> {
    let document = toml_edit::Document::parse(text).ok()?;
    let mut node = Node::Table(document.as_table());
    let mut found = None;
    for step in steps(field) {
        let Some(next) = node.child(step) else { break };
        found = next.span().or(found);
        node = next;
    }
    found.map(|s| line_column(text, s.start))
}

/// One step into a value: a key of an inline table, an element of an array.
fn step_value<'a>(v: &'a Value, step: Step<'_>) -> Option<&'a Value> {
    match (v, step) {
        (Value::InlineTable(t), Step::Key(k)) => t.get(k),
        (Value::Array(a), Step::Index(i)) => a.get(i),
        // A point's `x` and `y` are its two numbers.
        (Value::Array(a), Step::Key("x")) => a.get(0),
        (Value::Array(a), Step::Key("y")) => a.get(1),
        _ => None,
    }
}

/// A parse error of scenario text named `origin`: its position, its message
/// in the user's words, and the line it is on with a caret under it.
pub(crate) fn syntax(e: &toml::de::Error, text: &str, origin: &str) -> ScenarioError {
    let at = e.span().map(|s| line_column(text, s.start));
    let excerpt = match (e.span(), at) {
        (Some(span), Some((line, column))) => {
            let source = text.lines().nth(line - 1).unwrap_or_default();
            let width = text[span.clone()].chars().count().clamp(1, 60);
            let gutter = " ".repeat(line.to_string().len());
            format!(
                "{gutter} |\n{line} | {source}\n{gutter} | {}{}",
                " ".repeat(column - 1),
                "^".repeat(width)
            )
        }
        _ => String::new(),
    };
    ScenarioError::Syntax {
        origin: origin.to_string(),
        message: reword(e.message()),
        at,
        excerpt,
    }
}

/// serde's words for a parse problem, said for a user: a type error names
/// what was expected and what was found, an unknown key the nearest known
/// one.
pub fn reword(message: &str) -> String {
    let message = message.trim_end();
    if let Some(rest) = message.strip_prefix("invalid type: ") {
        if let Some((found, expected)) = rest.split_once(", expected ") {
            return format!(
                "expected {}, found {}",
                expected_words(expected),
                found_words(found)
            );
        }
    }
    if let Some(rest) = message.strip_prefix("unknown field `") {
        if let Some((key, known)) = rest.split_once("`, expected ") {
            let names: Vec<&str> = known.split('`').skip(1).step_by(2).collect();
            if let Some(best) = nearest(key, &names) {
                return format!("{message}; did you mean `{best}`?");
            }
        }
    }
    message.to_string()
}

fn expected_words(expected: &str) -> String {
    match expected.trim() {
        "i64" | "u64" | "i32" | "u32" | "usize" => "an integer".into(),
        "f64" | "f32" => "a number".into(),
        "a boolean" | "bool" => "true or false".into(),
        "a sequence" => "an array".into(),
        e if e.starts_with("struct ") || e == "a map" => "a table".into(),
        e => e.to_string(),
    }
}

fn found_words(found: &str) -> String {
    let found = found.trim();
    let quoted = |rest: &str| rest.trim().trim_matches('`').to_string();
    if let Some(rest) = found.strip_prefix("string ") {
        format!("the string {}", rest.trim())
    } else if let Some(rest) = found.strip_prefix("integer ") {
        format!("the integer {}", quoted(rest))
    } else if let Some(rest) = found.strip_prefix("floating point ") {
        format!("the number {}", quoted(rest))
    } else if let Some(rest) = found.strip_prefix("boolean ") {
        quoted(rest)
    } else if found == "sequence" {
        "an array".into()
    } else if found == "map" {
        "a table".into()
    } else {
        found.to_string()
    }
}

/// The known name nearest `key`, if one is near enough to be a slip: at
/// most a third of its letters (and at least one) apart.
fn nearest<'a>(key: &str, names: &[&'a str]) -> Option<&'a str> {
    let limit = (key.chars().count() / 3).max(1);
    (names.iter())
        .map(|n| (distance(key, n), *n))
        .filter(|&(d, _)| d <= limit)
        .min_by_key(|&(d, _)| d)
        .map(|(_, n)| n)
}

/// Edit distance (insertions, deletions, substitutions).
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (row[j + 1] + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != cb));
            diagonal = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "[area]\npolygon = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]\n\n\
                        [grid]\ncell = -1.0\n\n[[sensors]]\nkind = \"ugv\"\n\n\
                        [[sensors]]\nkind = \"uav\"\nradius = -3.0\nposition = [1.0, 2.0]\n";

    #[test]
    fn fields_are_found_where_the_file_writes_them() {
        assert_eq!(locate(TEXT, "grid.cell"), Some((5, 8)));
        assert_eq!(locate(TEXT, "sensors[1].radius"), Some((12, 10)));
        assert_eq!(locate(TEXT, "sensors[1].position.y"), Some((13, 18)));
        assert_eq!(locate(TEXT, "area.polygon[2].x"), Some((2, 38)));
        // A key the file leaves out: its table.
        assert_eq!(locate(TEXT, "sensors[0].radius"), Some((7, 1)));
        assert_eq!(locate(TEXT, "targets.count"), None);
    }

    #[test]
    fn parse_problems_are_said_in_a_users_words() {
        assert_eq!(
            reword(r#"invalid type: string "3", expected i64"#),
            r#"expected an integer, found the string "3""#
        );
        assert_eq!(
            reword("invalid type: floating point `2.5`, expected u32"),
            "expected an integer, found the number 2.5"
        );
        let unknown = reword("unknown field `speeed`, expected one of `seed`, `dt`, `duration`");
        assert!(unknown.ends_with("did you mean `seed`?"), "{unknown}");
        let far = reword("unknown field `colour`, expected one of `cell`, `inflation`");
        assert!(!far.contains("did you mean"), "{far}");
    }
}
