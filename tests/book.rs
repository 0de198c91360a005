//! Every ```sdf block in `book/` compiles; every ```sdf,fails block fails with the error quoted
//! on the `> error: …` line right after it. The book's structure (the
//! SUMMARY's links) is checked too, so the book builds with mdbook.

mod support;
use support::*;

#[test]
fn book_code_blocks_compile_or_fail_as_stated() {
    let src = root().join("book/src");
    let summary = std::fs::read_to_string(src.join("SUMMARY.md")).unwrap();
    let mut pages = vec![];
    for part in summary.split("](").skip(1) {
        let link = &part[..part.find(')').unwrap()];
        assert!(src.join(link).exists(), "SUMMARY.md links to a missing page {link}");
        pages.push(link.to_string());
    }
    assert!(pages.len() >= 6);
    let mut blocks = 0;
    for page in pages {
        let text = std::fs::read_to_string(src.join(&page)).unwrap();
        let mut rest = text.as_str();
        while let Some(start) = rest.find("```sdf") {
            let after = &rest[start + 6..];
            let (tag, body_start) = after.split_at(after.find('\n').unwrap());
            let end = body_start.find("\n```").unwrap();
            let code = &body_start[1..end];
            rest = &body_start[end + 4..];
            blocks += 1;
            let run = sdfc_with_stdin(&["check", "--diagnostic-format", "short", "-"], Some(code.as_bytes()));
            match tag.trim() {
                "" => assert_eq!(run.code, 0, "{page}: a block that should compile:\n{code}\n{}", run.stderr),
                ",fails" => {
                    assert_eq!(run.code, 1, "{page}: a block marked `fails` compiles:\n{code}");
                    // The stated error: the `> error: …` line after the block.
                    let stated = rest
                        .trim_start()
                        .strip_prefix("> error: ")
                        .and_then(|l| l.lines().next())
                        .unwrap_or_else(|| panic!("{page}: a failing block is followed by `> error: …`"));
                    assert!(run.stderr.contains(stated), "{page}: expected the error {stated:?}, got:\n{}", run.stderr);
                }
                other => panic!("{page}: unknown block tag {other:?}"),
            }
        }
    }
    assert!(blocks >= 8, "only {blocks} sdf blocks in the book");
}
