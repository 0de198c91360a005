//! The formatter's layout decisions, one snapshot per case; the properties over every scene of
//! the repository (idempotence, same AST, same comments) are in `tests/it/format.rs`.

use super::*;

fn check(src: &str) -> String {
    let out = format(FileId(0), src).unwrap_or_else(|d| panic!("{d:?}"));
    assert_eq!(format(FileId(0), &out).unwrap(), out, "formatting is not idempotent");
    out
}

#[test]
fn settings_stay_on_one_line_when_they_fit() {
    insta::assert_snapshot!(check(
        "material gold{color:#FFC860,roughness:.25,metallic:1,}\ncamera {position:[0,5.2,8.5], target: [0, 0.4, 0.4], fov: 38, aperture: 0.05, focus: 8.2, orthographic: false}"
    ));
}

#[test]
fn blocks_hold_one_item_per_line() {
    insta::assert_snapshot!(check(
        "scene { sphere(1) box(1).translate([2,0,0]); union(k:0.2){a b} for i in 0..3 { let s = 0.2 sphere(s) } }"
    ));
}

#[test]
fn long_chains_break_before_each_method() {
    insta::assert_snapshot!(check(
        "scene {\n  box([0.8, 0.8, 0.8], radius: 0.08).rotate([0, 25, 0]).translate([-2.0, 0.4, row1]).material(red).twist(0.4)\n  intersection { gyroid(scale: 9, thickness: 0.25) sphere(0.5) }.translate([-0.7, 0.5, row3]).material(white)\n}"
    ));
}

#[test]
fn operators_get_spaces_and_only_the_parentheses_they_need() {
    insta::assert_snapshot!(check(
        "let a = (1+2)*3-(4-5)-(-x)\nlet b = ((sphere(1)|box(1))&torus(1,0.2)).translate([0,1,0])\nlet c = -(a*b).x + a%2\nlet d = sphere(1) | box(1) | torus(1, 0.25) | cylinder(0.5, 2) | capsule(0.25, 0.6) | octahedron(0.55) | cone(0.4, 1)"
    ));
}

#[test]
fn comments_and_blank_lines_are_kept() {
    insta::assert_snapshot!(check(
        "// A header.\n\n\n\nlet a = 1 // one\n/* block */ let b = 2\n\nscene {\n    // the floor\n    plane() // flat\n\n\n    sphere(/* r */ 1).translate([0, 1, 0])\n        // lift it\n        .translate([0, 1, 0])\n    // the end\n}\n// trailing\n"
    ));
}

#[test]
fn items_that_would_run_together_get_a_separator() {
    insta::assert_snapshot!(check("scene { a, (b | c).translate([1, 0, 0]), p.x, -q, sphere(1) (d) }"));
}

#[test]
fn a_number_keeps_its_parentheses_before_a_method() {
    assert_eq!(check("let a = (0).displace(time) - (1.5).x\n"), "let a = (0).displace(time) - (1.5).x\n");
}

#[test]
fn a_line_comment_after_a_block_breaks_its_list() {
    assert_eq!(check("volume { e: union { a }, // why\np: 1 }\n"), "volume {\n    e: union {\n        a\n    }, // why\n    p: 1,\n}\n");
}

#[test]
fn syntax_errors_are_refused() {
    let err = format(FileId(0), "scene { sphere(1 }").unwrap_err();
    assert!(err.iter().any(|d| d.severity == crate::Severity::Error));
}
