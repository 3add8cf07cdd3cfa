//! The YAML tree of a camera file, read from saphyr-parser's events: each node with the
//! line it starts on and its tag, the fields a camera file holds looked up with errors
//! that name them, and OpenCV's matrices (`!!opencv-matrix`, `!!opencv-nd-matrix` and
//! ROS's untagged ones) checked against their shapes.

use std::borrow::Cow;

use saphyr_parser::{Event, Parser, Span, StrInput, Tag};

/// A YAML node as saphyr-parser's events give it: the line it starts on, its tag
/// (`!!opencv-matrix`: suffix `opencv-matrix`) and its value.
#[derive(Debug)]
pub(super) struct Node<'a> {
    pub(super) line: usize,
    pub(super) tag: Option<Cow<'a, Tag>>,
    pub(super) value: Value<'a>,
}

#[derive(Debug)]
pub(super) enum Value<'a> {
    /// A scalar's text, plain or quoted.
    Scalar(Cow<'a, str>),
    Seq(Vec<Node<'a>>),
    /// The entries in the file's order (keys are unique).
    Map(Vec<(Cow<'a, str>, Node<'a>)>),
}

type Events<'a> = Parser<'a, StrInput<'a>>;

/// Nesting far deeper than a camera file's 3 levels (fields, matrix, data) is refused
/// before the reader's recursion could exhaust the stack.
const MAX_DEPTH: usize = 16;

/// OpenCV writes `%YAML:1.0`, which YAML does not know, and its aruco samples have no
/// `---` after it: that first line becomes a comment (the line numbers stay).
pub(super) fn without_opencv_directive(text: &str) -> Cow<'_, str> {
    if text.starts_with("%YAML:") {
        Cow::Owned(format!("#{text}"))
    } else {
        Cow::Borrowed(text)
    }
}

/// The next event; a syntax error gives the line and column.
fn next_event<'a>(events: &mut Events<'a>) -> Result<(Event<'a>, Span), String> {
    match events.next() {
        Some(Ok(next)) => Ok(next),
        Some(Err(e)) => {
            let (at, info) = (e.marker(), e.info());
            Err(format!(
                "line {}, column {}: {info}",
                at.line(),
                at.col() + 1
            ))
        }
        None => Err("unexpected end of the YAML".to_owned()),
    }
}

/// The one document of `text` (a second one is refused).
pub(super) fn load(text: &str) -> Result<Node<'_>, String> {
    let mut events = Parser::new_from_str(text);
    let mut root = None;
    loop {
        match next_event(&mut events)? {
            (Event::StreamEnd, _) => return root.ok_or_else(|| "the file holds no YAML".into()),
            (e @ (Event::MappingStart(..) | Event::SequenceStart(..) | Event::Scalar(..)), s) => {
                if root.is_some() {
                    return Err(format!(
                        "line {}: a second YAML document: a camera file holds one",
                        s.start.line()
                    ));
                }
                root = Some(node(&mut events, e, s, 0)?);
            }
            _ => {}
        }
    }
}

/// The node that `event` starts, read to its end.
fn node<'a>(
    events: &mut Events<'a>,
    event: Event<'a>,
    span: Span,
    depth: usize,
) -> Result<Node<'a>, String> {
    let line = span.start.line();
    if depth > MAX_DEPTH {
        return Err(format!(
            "line {line}: nested deeper than {MAX_DEPTH} levels"
        ));
    }
    let (value, tag) = match event {
        Event::Scalar(text, _, _, tag) => (Value::Scalar(text), tag),
        Event::SequenceStart(_, tag) => (Value::Seq(items(events, line, depth)?), tag),
        Event::MappingStart(_, tag) => (Value::Map(entries(events, depth)?), tag),
        Event::Alias(_) => return Err(format!("line {line}: aliases (`*name`) are not read")),
        other => return Err(format!("line {line}: unexpected YAML event {other:?}")),
    };
    Ok(Node { line, tag, value })
}

/// The items of a sequence that starts on line `start` (which an error names: an
/// unclosed `[` is found where the input ends).
fn items<'a>(events: &mut Events<'a>, start: usize, depth: usize) -> Result<Vec<Node<'a>>, String> {
    let mut items = Vec::new();
    loop {
        let next = next_event(events)
            .map_err(|e| format!("{e} (in the sequence that starts on line {start})"))?;
        match next {
            (Event::SequenceEnd, _) => return Ok(items),
            (e, s) => items.push(node(events, e, s, depth + 1)?),
        }
    }
}

fn entries<'a>(
    events: &mut Events<'a>,
    depth: usize,
) -> Result<Vec<(Cow<'a, str>, Node<'a>)>, String> {
    let mut entries: Vec<(Cow<'a, str>, Node<'a>)> = Vec::new();
    loop {
        let (key, span) = next_event(events)?;
        let line = span.start.line();
        let key = match key {
            Event::MappingEnd => return Ok(entries),
            Event::Scalar(key, ..) => key,
            _ => return Err(format!("line {line}: a key that is not a name")),
        };
        if entries.iter().any(|(k, _)| *k == key) {
            return Err(format!("line {line}: `{key}` is given twice"));
        }
        let (e, s) = next_event(events)?;
        entries.push((key, node(events, e, s, depth + 1)?));
    }
}

pub(super) type Map<'a> = [(Cow<'a, str>, Node<'a>)];

pub(super) fn get<'m, 'a>(m: &'m Map<'a>, key: &str) -> Option<&'m Node<'a>> {
    m.iter().find(|(k, _)| k == key).map(|(_, v)| v)
}

pub(super) fn field<'m, 'a>(m: &'m Map<'a>, key: &str) -> Result<&'m Node<'a>, String> {
    get(m, key).ok_or_else(|| format!("no `{key}`"))
}

/// A size (pixels, rows): a whole number >= 1, written as an integer or a real.
pub(super) fn size(n: &Node, key: &str) -> Result<u32, String> {
    let Value::Scalar(s) = &n.value else {
        return Err(format!("line {}: `{key}` is not a number", n.line));
    };
    s.parse::<u32>()
        .ok()
        .or_else(|| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.fract() == 0.0 && *v >= 1.0 && *v < 1e9)
                .map(|v| v as u32)
        })
        .filter(|v| *v >= 1)
        .ok_or_else(|| {
            format!(
                "line {}: `{key}` is `{s}`, not a size (a whole number >= 1)",
                n.line
            )
        })
}

pub(super) fn sequence<'m, 'a>(n: &'m Node<'a>, key: &str) -> Result<&'m [Node<'a>], String> {
    match &n.value {
        Value::Seq(items) => Ok(items),
        _ => Err(format!("line {}: `{key}` is not a sequence", n.line)),
    }
}

/// The suffixes of OpenCV's tags for a dense matrix (rows, cols, dt, data) and for an
/// n-dimensional one (sizes, dt, data: OpenCV 5 writes a 1-D array so).
const OPENCV_MATRIX: &str = "opencv-matrix";
const OPENCV_ND_MATRIX: &str = "opencv-nd-matrix";

/// A matrix node's `data`, checked against its shape: `rows` x `cols` for
/// `!!opencv-matrix` (and for an untagged ROS matrix that gives both), `sizes` for
/// `!!opencv-nd-matrix`.
pub(super) fn matrix(m: &Map, key: &str) -> Result<Vec<f64>, String> {
    let n = field(m, key)?;
    let Value::Map(node) = &n.value else {
        return Err(format!(
            "line {}: `{key}` is not a matrix (rows, cols, data)",
            n.line
        ));
    };
    let part = |k: &str| field(node, k).map_err(|e| format!("line {}: `{key}`: {e}", n.line));
    let dim = |k: &str| part(k).and_then(|d| size(d, &format!("{key}.{k}")));
    let data_key = format!("{key}.data");
    let data = sequence(part("data")?, &data_key)?
        .iter()
        .map(|i| {
            match &i.value {
                Value::Scalar(s) => s.parse::<f64>().ok().filter(|v| v.is_finite()),
                _ => None,
            }
            .ok_or_else(|| {
                format!(
                    "line {}: `{data_key}` holds a value that is not a finite number",
                    i.line
                )
            })
        })
        .collect::<Result<Vec<f64>, String>>()?;
    let shape = match n.tag.as_deref().map(|t| t.suffix.as_str()) {
        Some(OPENCV_MATRIX) => Some(vec![dim("rows")?, dim("cols")?]),
        Some(OPENCV_ND_MATRIX) => {
            let sizes_key = format!("{key}.sizes");
            let sizes = sequence(part("sizes")?, &sizes_key)?;
            Some(
                sizes
                    .iter()
                    .map(|d| size(d, &sizes_key))
                    .collect::<Result<_, _>>()?,
            )
        }
        Some(other) => {
            return Err(format!(
                "line {}: `{key}` is tagged `{other}`: only {OPENCV_MATRIX}, \
                 {OPENCV_ND_MATRIX} and untagged matrices (rows, cols, data) are read",
                n.line
            ));
        }
        None => dim("rows").and_then(|r| Ok(vec![r, dim("cols")?])).ok(),
    };
    if let Some(shape) = shape {
        let values: usize = shape.iter().map(|&d| d as usize).product();
        if values != data.len() {
            let dims: Vec<String> = shape.iter().map(u32::to_string).collect();
            return Err(format!(
                "line {}: `{key}` is {} but its data holds {} values",
                n.line,
                dims.join(" x "),
                data.len()
            ));
        }
    }
    Ok(data)
}
