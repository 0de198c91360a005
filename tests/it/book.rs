//! Every ```sdf block in `book/` compiles; every ```sdf,fails block fails with the error quoted
//! on the `> error: …` line right after it. The book's structure (the
//! SUMMARY's links) is checked too, so the book builds with mdbook.

use crate::support::*;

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
    let mut pictures = 0;
    let mut included = std::collections::BTreeSet::new();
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
            // `{{#include scenes/x.sdf}}` (mdbook's include): the scene file itself is checked, so
            // that its imports resolve next to it, and its picture must follow the block.
            let run = if let Some(inc) = code.trim().strip_prefix("{{#include ").and_then(|c| c.strip_suffix("}}")) {
                let dir = src.join(&page).parent().unwrap().to_path_buf();
                let file = dir.join(inc);
                assert!(file.exists(), "{page}: includes a missing {inc}");
                included.insert(file.canonicalize().unwrap());
                let name = std::path::Path::new(inc).file_stem().unwrap().to_str().unwrap().to_string();
                let picture = format!("pictures/{name}.png");
                assert!(rest.trim_start().starts_with(&format!("![{name}]({picture})")), "{page}: {inc} is not followed by its picture");
                let png = dir.join(&picture);
                let img = image::open(&png).unwrap_or_else(|e| panic!("{page}: {}: {e} (run book/render-pictures.sh)", png.display()));
                assert!(img.width() <= 480 && img.height() <= 320, "{page}: {picture} is not small");
                pictures += 1;
                sdfc(&["check", "--diagnostic-format", "short", file.to_str().unwrap()])
            } else {
                sdfc_with_stdin(&["check", "--diagnostic-format", "short", "-"], Some(code.as_bytes()))
            };
            match tag.trim() {
                // `unformatted`: a scene shown before `sdfc fmt` (tests/it/format.rs checks the next block is its layout).
                "" | ",unformatted" => assert_eq!(run.code, 0, "{page}: a block that should compile:\n{code}\n{}", run.stderr),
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
    // Every scene kept for the book is on a page, with its picture.
    for scenes in [src.join("scenes"), src.join("reference/scenes")] {
        for e in std::fs::read_dir(&scenes).unwrap() {
            let path = e.unwrap().path();
            if path.extension().is_some_and(|x| x == "sdf") {
                assert!(included.contains(&path.canonicalize().unwrap()), "{} is on no page", path.display());
            }
        }
    }
    assert!(pictures >= 50, "only {pictures} reference pictures");
}

/// The Embedding chapter names the ABI version the emitter writes, and its standalone recipe
/// uses the depth test that keeps misses (the sky is drawn at the far depth).
#[test]
fn the_embedding_chapter_names_the_current_abi() {
    let text = std::fs::read_to_string(root().join("book/src/embedding.md")).unwrap();
    let version = format!("**ABI version {}.{}**", sdfc_wgsl::emit::ABI_VERSION, sdfc_wgsl::emit::ABI_MINOR);
    assert!(text.contains(&version), "the Embedding chapter does not say {version}");
    assert!(text.contains("depth test on (`LessEqual`"), "the standalone recipe's depth test");
}

/// How much each blend swells an outer corner, as *How to fillet an inside corner* states it:
/// the distance changes sign there, and the exact pattern keeps every outer face where drawn.
#[test]
fn blends_swell_outer_corners_by_what_the_book_says() {
    let page = std::fs::read_to_string(root().join("book/src/fillet-inside-corner.md")).unwrap();
    let dir = scratch("book-fillet");
    for (blend, formula, factor) in
        [("round", "`k (1 − 1/√2)`", 1.0 - 0.5f64.sqrt()), ("smooth", "`k / 4`", 0.25), ("chamfer", "`k / 2`", 0.5)]
    {
        assert!(page.contains(&format!("| `{blend}: k` | {formula}")), "the page's row for {blend}");
        let scene = dir.join(format!("{blend}.sdf"));
        std::fs::write(
            &scene,
            format!(
                "scene {{ union({blend}: 6) {{ box([20, 3, 10]).translate([10, 1.5, 0]) box([3, 20, 10]).translate([1.5, 10, 0]) }} }}\n"
            ),
        )
        .unwrap();
        let edge = 6.0 * factor;
        let run = sdfc(&[
            "eval",
            scene.to_str().unwrap(),
            "--at",
            &format!("{},1.5,0", -edge + 0.01),
            "--at",
            &format!("{},1.5,0", -edge - 0.01),
        ]);
        let d: Vec<f64> = run.stdout.lines().map(|l| l.parse().unwrap()).collect();
        assert!(d[0] < 0.0 && d[1] > 0.0, "{blend}: the surface is not at {edge} outside: {d:?}");
    }
    let exact = root().join("book/src/scenes/fillet_exact.sdf");
    let mut args = vec!["eval".to_string(), exact.to_str().unwrap().to_string()];
    for i in 0..=20 {
        args.extend(["--at".into(), format!("-0.01,{i},0"), "--at".into(), format!("{i},-0.01,0")]);
    }
    args.extend(["--at".into(), "4.2,4.2,0".into()]);
    let run = sdfc(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let d: Vec<f64> = run.stdout.lines().map(|l| l.parse().unwrap()).collect();
    let (last, outline) = d.split_last().unwrap();
    assert!(outline.iter().all(|&v| v > 0.0), "the exact fillet crosses the outline: {outline:?}");
    assert!(*last < 0.0, "the fillet is not there: {last}");
}
