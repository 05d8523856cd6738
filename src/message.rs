//! Messages for a terminal or a log, whatever names and values they quote: one line, no
//! character that a terminal would act on, and a bounded length. The Rust master and fmu-build
//! print every error and log line through [`one_line`], so that a file name with a newline, a
//! `--connect` pair with an escape sequence or a batch line of megabytes cannot forge, split or
//! flood what the user reads.

use std::fmt::Write;

/// The most characters of a message; a longer one keeps its beginning and its end.
pub const MAX_CHARS: usize = 2000;

/// Whether `c` is escaped: the control characters (C0, DEL, C1) and the Unicode characters that
/// reorder or hide the text around them (bidirectional embeddings, overrides and isolates, the
/// zero-width characters, the line and paragraph separators).
fn escaped(c: char) -> bool {
    c.is_control() || matches!(c, '\u{200B}'..='\u{200F}' | '\u{2028}'..='\u{202E}' | '\u{2066}'..='\u{2069}' | '\u{FEFF}')
}

/// `message` on one line: `\n`, `\r`, `\t` as those two characters, any other escaped
/// character as `\u{...}`; at most [`MAX_CHARS`] characters of it, the middle of a longer one
/// replaced by how many characters were left out.
pub fn one_line(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(4 * MAX_CHARS));
    let n = message.chars().count();
    let (head, tail) = if n > MAX_CHARS { (MAX_CHARS / 2, MAX_CHARS / 2) } else { (n, 0) };
    let push = |out: &mut String, c: char| match c {
        '\n' => out.push_str("\\n"),
        '\r' => out.push_str("\\r"),
        '\t' => out.push_str("\\t"),
        c if escaped(c) => {
            let _ = write!(out, "\\u{{{:x}}}", c as u32);
        }
        c => out.push(c),
    };
    message.chars().take(head).for_each(|c| push(&mut out, c));
    if tail > 0 {
        let _ = write!(out, " [... {} characters left out ...] ", n - head - tail);
        message.chars().skip(n - tail).for_each(|c| push(&mut out, c));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_is_one_line_of_printable_text_and_bounded() {
        assert_eq!(one_line("plain: \"x\" is not one"), "plain: \"x\" is not one");
        assert_eq!(one_line("new\nline.fmu\r\t"), "new\\nline.fmu\\r\\t");
        assert_eq!(one_line("esc \u{1b}[2J bell \u{7} del \u{7f} c1 \u{85}"), "esc \\u{1b}[2J bell \\u{7} del \\u{7f} c1 \\u{85}");
        assert_eq!(one_line("rtl \u{202e}cod.exe zw\u{200b} ls\u{2028}"), "rtl \\u{202e}cod.exe zw\\u{200b} ls\\u{2028}");
        assert_eq!(one_line("é💥 ünïcode"), "é💥 ünïcode");
        let long = format!("--set plant.m={}: not a number", "9".repeat(8 << 20));
        let short = one_line(&long);
        assert!(short.chars().count() < MAX_CHARS + 60, "{}", short.len());
        assert!(short.starts_with("--set plant.m=999") && short.ends_with("99: not a number"), "{short}");
        assert!(short.contains(&format!("[... {} characters left out ...]", long.chars().count() - MAX_CHARS)), "{short}");
        assert_eq!(one_line(&"x".repeat(MAX_CHARS)), "x".repeat(MAX_CHARS));
    }
}
