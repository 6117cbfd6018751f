//! The linear pre-scan of a graph file's text, before the RON parser sees it: string literals
//! longer than the limit are refused at their position (the parser's cost grows with the
//! square of an escaped string's length), the top-level `version` value is located (so a bad
//! version is reported where it is written) and the entries of the top-level `nodes` list are
//! counted (so a file beyond the node limit is refused before it is parsed). Also the mapping
//! of byte offsets to line and column.

/// 1-based line and column (in characters) of byte `offset` of `text`.
pub(super) fn position(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = 1 + before.bytes().filter(|&b| b == b'\n').count();
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, 1 + before[line_start..].chars().count())
}

/// What the linear pre-scan of a file's text found.
pub(super) struct Scanned {
    /// Byte offset of the top-level `version` field's value.
    pub version_at: Option<usize>,
    /// Entries of the top-level `nodes` list.
    pub nodes: usize,
}

fn skip_trivia(b: &[u8], mut i: usize) -> usize {
    loop {
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        if b.get(i) == Some(&b'/') && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b.get(i) == Some(&b'/') && b.get(i + 1) == Some(&b'*') {
            // Block comments nest in RON.
            let mut level = 0usize;
            while i < b.len() {
                if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                    level += 1;
                    i += 2;
                } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                    level -= 1;
                    i += 2;
                    if level == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else {
            return i;
        }
    }
}

fn is_ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// One pass over the text, before the RON parser sees it: refuses string literals longer than
/// `max_string` (at the literal), finds the top-level `version` value and counts the entries of
/// the top-level `nodes` list. Linear in the text; tolerant of text that does not parse (the
/// parser reports that).
pub(super) fn scan(text: &str, max_string: usize) -> Result<Scanned, (usize, String)> {
    let b = text.as_bytes();
    let mut out = Scanned {
        version_at: None,
        nodes: 0,
    };
    let mut depth = 0usize;
    let mut nodes_list_next = false;
    let mut nodes_depth: Option<usize> = None;
    let too_long = |start: usize, end: usize| {
        (
            start,
            format!(
                "a string of {} bytes is beyond the {} KiB limit of one string in a graph file",
                end - start,
                max_string / 1024
            ),
        )
    };
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        match c {
            b'/' if matches!(b.get(i + 1), Some(b'/' | b'*')) => i = skip_trivia(b, i),
            b'"' => {
                let mut j = i + 1;
                while j < b.len() && b[j] != b'"' {
                    j += if b[j] == b'\\' { 2 } else { 1 };
                }
                let end = j.min(b.len());
                if end - i > max_string {
                    return Err(too_long(i, end));
                }
                i = end + 1;
            }
            b'r' if (i == 0 || !is_ident(b[i - 1]))
                && matches!(b.get(i + 1), Some(b'#' | b'"')) =>
            {
                let mut j = i + 1;
                while b.get(j) == Some(&b'#') {
                    j += 1;
                }
                if b.get(j) == Some(&b'"') {
                    let closing = format!("\"{}", "#".repeat(j - i - 1));
                    let end = text[j + 1..]
                        .find(&closing)
                        .map_or(b.len(), |k| j + 1 + k + closing.len());
                    if end - i > max_string {
                        return Err(too_long(i, end));
                    }
                    i = end;
                } else {
                    // A raw identifier (`r#name`).
                    i = j;
                }
            }
            b'\'' => {
                // A char literal: '"', '\'' and '\u{..}' must not start a string.
                let mut j = i + 1;
                if b.get(j) == Some(&b'\\') {
                    j += 2;
                }
                while j < b.len() && b[j] != b'\'' && j - i < 16 {
                    j += 1;
                }
                i = j + 1;
            }
            b'(' | b'[' | b'{' => {
                if c == b'(' && nodes_depth == Some(depth) {
                    out.nodes += 1;
                }
                if c == b'[' && depth == 1 && nodes_list_next {
                    nodes_depth = Some(2);
                }
                nodes_list_next = false;
                depth += 1;
                i += 1;
            }
            b')' | b']' | b'}' => {
                depth = depth.saturating_sub(1);
                if nodes_depth.is_some_and(|d| depth < d) {
                    nodes_depth = None;
                }
                nodes_list_next = false;
                i += 1;
            }
            c if is_ident(c) => {
                let start = i;
                while i < b.len() && is_ident(b[i]) {
                    i += 1;
                }
                nodes_list_next = false;
                if depth == 1 && !c.is_ascii_digit() {
                    let colon = skip_trivia(b, i);
                    if b.get(colon) == Some(&b':') {
                        let value = skip_trivia(b, colon + 1);
                        match &text[start..i] {
                            "version" if out.version_at.is_none() => out.version_at = Some(value),
                            "nodes" => nodes_list_next = true,
                            _ => {}
                        }
                        i = colon + 1;
                    }
                }
            }
            _ => i += 1,
        }
    }
    Ok(out)
}
