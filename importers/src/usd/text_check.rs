//! A nesting-depth pre-scan of USD text layers (docs/architecture.md § Hardening).
//!
//! openusd's `.usda` parser recurses once per nested prim, dictionary, tuple or array,
//! so ~10,000 nested prims overflow any stack, and its paths are whole strings (every
//! prim path is rebuilt from its parent's), so deep nesting also costs time quadratic in
//! the depth. Counting brackets outside strings and comments is linear and allocation
//! free, so a layer nested deeper than `max_nesting_depth` is refused before it is parsed.

/// The deepest bracket nesting (`{`, `[`, `(`) of USD text outside strings, asset paths
/// and comments, stopping as soon as it exceeds `max`. Returns (depth, line of the
/// deepest bracket, 1-based).
pub fn nesting_depth(text: &[u8], max: u32) -> (u32, usize) {
    let (mut depth, mut deepest, mut deepest_line, mut line) = (0u32, 0u32, 1usize, 1usize);
    let mut i = 0;
    let starts = |i: usize, pat: &[u8]| text.get(i..i + pat.len()) == Some(pat);
    while i < text.len() {
        let b = text[i];
        match b {
            b'\n' => line += 1,
            b'#' => {
                while i < text.len() && text[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' | b'\'' => {
                let triple = [b, b, b];
                if starts(i, &triple) {
                    // A triple-quoted string may span lines and holds any single quotes.
                    i += 3;
                    while i < text.len() && !starts(i, &triple) {
                        if text[i] == b'\\' {
                            i += 1;
                        } else if text[i] == b'\n' {
                            line += 1;
                        }
                        i += 1;
                    }
                    i += 3;
                } else {
                    i += 1;
                    while i < text.len() && text[i] != b && text[i] != b'\n' {
                        if text[i] == b'\\' {
                            i += 1;
                        }
                        i += 1;
                    }
                    i += 1;
                }
                continue;
            }
            b'@' => {
                if starts(i, b"@@@") {
                    i += 3;
                    while i < text.len() && !starts(i, b"@@@") {
                        if starts(i, b"\\@@@") {
                            i += 1;
                        }
                        i += 1;
                    }
                    i += 3;
                } else {
                    i += 1;
                    while i < text.len() && text[i] != b'@' && text[i] != b'\n' {
                        i += 1;
                    }
                    i += 1;
                }
                continue;
            }
            b'{' | b'[' | b'(' => {
                depth += 1;
                if depth > deepest {
                    (deepest, deepest_line) = (depth, line);
                    if deepest > max {
                        return (deepest, deepest_line);
                    }
                }
            }
            b'}' | b']' | b')' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    (deepest, deepest_line)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brackets_in_strings_comments_and_asset_paths_do_not_count() {
        let text = br#"#usda 1.0 ((((
def "A" (doc = """ {{{{ " ' """) {
    string s = "{{ \" {{"
    asset a = @./a{{{.usda@
    asset b = @@@x@@ {{ \@@@ {{@@@
    int[] x = [1, 2]  # {{{{
}
"#;
        assert_eq!(nesting_depth(text, 64), (2, 6));
    }

    #[test]
    fn deep_nesting_stops_at_the_limit() {
        let text = "def \"A\" {\n".repeat(10_000);
        assert_eq!(nesting_depth(text.as_bytes(), 256), (257, 257));
    }
}
