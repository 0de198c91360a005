//! A package's model read back: its build as triangles in build coordinates (every item's
//! object, its mesh or its components', placed by the item's and the components'
//! transforms), its unit, and the level sets it holds (`crate::implicit`'s graphs as
//! expressions).
//!
//! Everything the core specification requires of a reader is checked: the model's namespace,
//! the unit, vertex indices within their mesh, references to objects that exist, components
//! without cycles. Colour and material properties are read past.

use crate::implicit::{Reader, Value};
use crate::{Error, Unit, err, ns, package};
use roxmltree::{Document, Node, ParsingOptions};
use sdfc_ir::aabb::Aabb;
use sdfc_ir::expr::{ExprId, Exprs};
use sdfc_ir::imported::field::ImportedField;
use sdfc_ir::real::{Real, Sym, SymArena, math};
use std::collections::HashMap;

/// A 4×3 affine transform as 3MF writes it: `m00 m01 m02 m10 … m32`, a point `(x, y, z)` going
/// to `(x m00 + y m10 + z m20 + m30, …)`.
pub type Matrix = [f64; 12];

pub const IDENTITY: Matrix = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];

/// `m` applied to `p`.
pub fn apply(m: &Matrix, p: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|j| p[0] * m[j] + p[1] * m[3 + j] + p[2] * m[6 + j] + m[9 + j])
}

/// `a` then `b`.
pub fn then(a: &Matrix, b: &Matrix) -> Matrix {
    let mut out = [0.0; 12];
    for r in 0..4 {
        for c in 0..3 {
            let mut v = if r == 3 { b[9 + c] } else { 0.0 };
            for k in 0..3 {
                v += a[r * 3 + k] * b[k * 3 + c];
            }
            out[r * 3 + c] = v;
        }
    }
    out
}

/// The triangles of a model's build, in build coordinates, and the colour of each (sRGB with
/// alpha) where a colour group gives it one.
#[derive(Clone, Debug, Default)]
pub struct BuildMesh {
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    pub colors: Vec<Option<[u8; 4]>>,
}

/// `#RRGGBB` or `#RRGGBBAA`.
fn color(text: &str) -> Option<[u8; 4]> {
    let h = text.strip_prefix('#')?;
    let byte = |i: usize| h.get(i..i + 2).and_then(|b| u8::from_str_radix(b, 16).ok());
    match h.len() {
        6 => Some([byte(0)?, byte(2)?, byte(4)?, 255]),
        8 => Some([byte(0)?, byte(2)?, byte(4)?, byte(6)?]),
        _ => None,
    }
}

/// A model's XML, parsed.
pub struct Model<'x> {
    pub unit: Unit,
    doc: &'x Document<'x>,
    objects: HashMap<u32, Node<'x, 'x>>,
    functions: HashMap<u32, Node<'x, 'x>>,
    /// The materials extension's colour groups, by id.
    color_groups: HashMap<u32, Vec<[u8; 4]>>,
    items: Vec<(u32, Matrix)>,
}

/// The root model part of a package, as text.
pub fn model_text(bytes: &[u8]) -> Result<String, Error> {
    package::model_text(bytes)
}

/// Nesting deeper than this is refused: no model needs it, and a reader must not recurse
/// without end on a hostile one.
const MAX_DEPTH: u32 = 64;

pub fn parse(text: &str) -> Result<Document<'_>, Error> {
    let options = ParsingOptions { allow_dtd: false, ..ParsingOptions::default() };
    Document::parse_with_options(text, options).map_err(|e| Error(format!("the model is not well-formed XML: {e}")))
}

fn number(node: Node<'_, '_>, name: &str) -> Result<f64, Error> {
    let text = node.attribute(name).ok_or_else(|| Error(format!("a `{}` has no `{name}`", node.tag_name().name())))?;
    let v = match text.trim() {
        "INF" | "+INF" => f64::INFINITY,
        "-INF" => f64::NEG_INFINITY,
        t => t.parse::<f64>().map_err(|_| Error(format!("`{name}` of a `{}` is not a number: `{t}`", node.tag_name().name())))?,
    };
    Ok(v)
}

pub(crate) fn id(node: Node<'_, '_>, name: &str) -> Result<u32, Error> {
    let text = node.attribute(name).ok_or_else(|| Error(format!("a `{}` has no `{name}`", node.tag_name().name())))?;
    text.trim().parse::<u32>().map_err(|_| Error(format!("`{name}` of a `{}` is not a resource id: `{text}`", node.tag_name().name())))
}

fn matrix(node: Node<'_, '_>, name: &str) -> Result<Matrix, Error> {
    let Some(text) = node.attribute(name) else { return Ok(IDENTITY) };
    let v: Vec<f64> = text
        .split_whitespace()
        .map(str::parse)
        .collect::<Result<_, _>>()
        .map_err(|_| Error(format!("`{name}` is not twelve numbers: `{text}`")))?;
    let m: Matrix = v.try_into().map_err(|_| Error(format!("`{name}` is not twelve numbers: `{text}`")))?;
    if m.iter().any(|x| !x.is_finite()) {
        return err(format!("`{name}` holds a number that is not finite"));
    }
    Ok(m)
}

impl<'x> Model<'x> {
    pub fn of(doc: &'x Document<'x>) -> Result<Model<'x>, Error> {
        let root = doc.root_element();
        if !(root.tag_name().name() == "model" && root.tag_name().namespace() == Some(ns::CORE)) {
            return err(format!("the model part's root is not a 3MF model (`model` in {})", ns::CORE));
        }
        let unit = match root.attribute("unit") {
            None => Unit::Millimeter,
            Some(u) => Unit::by_name(u).ok_or_else(|| Error(format!("`{u}` is not a 3MF unit")))?,
        };
        let child = |n: Node<'x, 'x>, name: &str| n.children().find(|c| c.is_element() && c.tag_name().name() == name);
        let resources = child(root, "resources").ok_or_else(|| Error("the model has no resources".into()))?;
        let (mut objects, mut functions, mut color_groups) = (HashMap::new(), HashMap::new(), HashMap::new());
        for r in resources.children().filter(|c| c.is_element()) {
            match (r.tag_name().namespace(), r.tag_name().name()) {
                (Some(ns::CORE), "object") => {
                    objects.insert(id(r, "id")?, r);
                }
                (Some(ns::IMPLICIT), "implicitfunction") => {
                    functions.insert(id(r, "id")?, r);
                }
                (Some(ns::MATERIAL), "colorgroup") => {
                    let colors = r
                        .children()
                        .filter(|c| c.is_element() && c.tag_name().name() == "color")
                        .map(|c| {
                            let t = c.attribute("color").unwrap_or_default();
                            color(t).ok_or_else(|| Error(format!("`{t}` is not a colour `#RRGGBB` or `#RRGGBBAA`")))
                        })
                        .collect::<Result<_, _>>()?;
                    color_groups.insert(id(r, "id")?, colors);
                }
                _ => {}
            }
        }
        let build = child(root, "build").ok_or_else(|| Error("the model has no build".into()))?;
        let mut items = vec![];
        for item in build.children().filter(|c| c.is_element() && c.tag_name().name() == "item") {
            let object = id(item, "objectid")?;
            if !objects.contains_key(&object) {
                return err(format!("a build item names object {object}, which the model does not define"));
            }
            items.push((object, matrix(item, "transform")?));
        }
        Ok(Model { unit, doc, objects, functions, color_groups, items })
    }

    pub fn document(&self) -> &'x Document<'x> {
        self.doc
    }

    /// The build items: each object and its transform to build coordinates.
    pub fn items(&self) -> &[(u32, Matrix)] {
        &self.items
    }

    pub fn object(&self, id: u32) -> Option<Node<'x, 'x>> {
        self.objects.get(&id).copied()
    }

    pub fn function(&self, id: u32) -> Option<Node<'x, 'x>> {
        self.functions.get(&id).copied()
    }

    /// Every mesh of the build, placed, in one list of triangles.
    pub fn build_mesh(&self) -> Result<BuildMesh, Error> {
        let mut out = BuildMesh::default();
        for (object, m) in &self.items {
            self.add_object(*object, m, 0, &mut out)?;
        }
        Ok(out)
    }

    /// The mesh of object `id` (its own, or its components') placed by `m`.
    pub fn add_object(&self, id: u32, m: &Matrix, depth: u32, out: &mut BuildMesh) -> Result<(), Error> {
        if depth > MAX_DEPTH {
            return err(format!("components nest deeper than {MAX_DEPTH} objects (or refer to each other in a cycle) at object {id}"));
        }
        let object = self.object(id).ok_or_else(|| Error(format!("object {id} is referred to but not defined")))?;
        for part in object.children().filter(|c| c.is_element()) {
            match part.tag_name().name() {
                "mesh" => {
                    let first = out.triangles.len();
                    mesh(part, m, out)?;
                    self.color_triangles(object, part, first, out);
                }
                "components" => {
                    for c in part.children().filter(|c| c.is_element() && c.tag_name().name() == "component") {
                        let inner = then(&matrix(c, "transform")?, m);
                        self.add_object(crate::read::id(c, "objectid")?, &inner, depth + 1, out)?;
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }
}

impl Model<'_> {
    /// The colours of the triangles from `first` on, of `mesh` in `object`: a triangle's own
    /// property (`pid`, `p1`), else the object's (`pid`, `pindex`), where it is a colour group's.
    fn color_triangles(&self, object: Node<'_, '_>, mesh: Node<'_, '_>, first: usize, out: &mut BuildMesh) {
        let pick = |pid: Option<&str>, index: Option<&str>| -> Option<[u8; 4]> {
            let group = self.color_groups.get(&pid?.trim().parse().ok()?)?;
            group.get(index?.trim().parse::<usize>().ok()?).copied()
        };
        let default = pick(object.attribute("pid"), object.attribute("pindex"));
        let triangles = mesh.children().find(|c| c.is_element() && c.tag_name().name() == "triangles");
        let mut own = triangles.into_iter().flat_map(|t| t.children().filter(|c| c.is_element() && c.tag_name().name() == "triangle"));
        for _ in first..out.triangles.len() {
            let t = own.next();
            let c = t.and_then(|t| pick(t.attribute("pid").or(object.attribute("pid")), t.attribute("p1"))).or(default);
            out.colors.push(c);
        }
    }
}

/// A `<mesh>`'s triangles, placed by `m`.
pub fn mesh(node: Node<'_, '_>, m: &Matrix, out: &mut BuildMesh) -> Result<(), Error> {
    let base = out.positions.len();
    let section = |name: &str| node.children().find(|c| c.is_element() && c.tag_name().name() == name);
    let vertices = section("vertices").ok_or_else(|| Error("a mesh has no vertices".into()))?;
    for v in vertices.children().filter(|c| c.is_element() && c.tag_name().name() == "vertex") {
        let p = [number(v, "x")?, number(v, "y")?, number(v, "z")?];
        if p.iter().any(|c| !c.is_finite()) {
            return err("a vertex has a coordinate that is not finite");
        }
        out.positions.push(apply(m, p));
    }
    let count = out.positions.len() - base;
    let triangles = section("triangles").ok_or_else(|| Error("a mesh has no triangles".into()))?;
    for t in triangles.children().filter(|c| c.is_element() && c.tag_name().name() == "triangle") {
        let mut tri = [0u32; 3];
        for (k, name) in ["v1", "v2", "v3"].iter().enumerate() {
            let i = id(t, name)? as usize;
            if i >= count {
                return err(format!("a triangle refers to vertex {i} of a mesh of {count} vertices"));
            }
            tri[k] = (base + i) as u32;
        }
        out.triangles.push(tri);
    }
    Ok(())
}

/// The build of the package in `bytes` as triangles.
pub fn build_mesh(bytes: &[u8]) -> Result<(Unit, BuildMesh), Error> {
    let text = model_text(bytes)?;
    let doc = parse(&text)?;
    let model = Model::of(&doc)?;
    let mesh = model.build_mesh()?;
    if mesh.triangles.is_empty() {
        return err("the model's build holds no mesh triangles");
    }
    Ok((model.unit, mesh))
}

/// `m`'s inverse, if it has one.
pub fn inverse(m: &Matrix) -> Option<Matrix> {
    let a = |r: usize, c: usize| m[r * 3 + c];
    let det = a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1)) - a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0))
        + a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0));
    if !(det.abs() > 1e-300) || !det.is_finite() {
        return None;
    }
    let mut n = [0.0; 12];
    for r in 0..3 {
        for c in 0..3 {
            // The cofactor of (c, r), over the determinant.
            let (r1, r2) = ((c + 1) % 3, (c + 2) % 3);
            let (c1, c2) = ((r + 1) % 3, (r + 2) % 3);
            n[r * 3 + c] = (a(r1, c1) * a(r2, c2) - a(r1, c2) * a(r2, c1)) / det;
        }
    }
    for c in 0..3 {
        n[9 + c] = -(0..3).map(|r| m[9 + r] * n[r * 3 + c]).sum::<f64>();
    }
    Some(n)
}

/// `m` applied to the point `p` of expressions.
fn apply_expr(m: &Matrix, p: [ExprId; 3], exprs: &mut Exprs) -> [ExprId; 3] {
    std::array::from_fn(|c| {
        let mut acc = exprs.constant(m[9 + c]);
        for r in 0..3 {
            let k = exprs.constant(m[r * 3 + c]);
            let t = exprs.mul(p[r], k);
            acc = exprs.add(t, acc);
        }
        acc
    })
}

/// The level sets of a package's build as one distance field: the union of each build item's
/// level set, its function's channel at the point (through the item's and the level set's
/// transforms), cut to the box of its evaluation mesh.
pub fn level_set(bytes: &[u8], path: &str) -> Result<ImportedField, Error> {
    let text = model_text(bytes)?;
    let doc = parse(&text)?;
    let model = Model::of(&doc)?;
    let mut exprs = Exprs::default();
    let point = [0, 1, 2].map(|i| exprs.point(i));
    let mut distance: Option<ExprId> = None;
    let mut bounds = Aabb::EMPTY;
    let functions = |id: u32| model.function(id);
    let reader = Reader { functions: &functions };
    for (object, item) in model.items() {
        let node = model.object(*object).expect("build items name objects the model defines");
        let Some(ls) = node
            .children()
            .find(|c| c.is_element() && c.tag_name().name() == "levelset" && c.tag_name().namespace() == Some(ns::VOLUMETRIC))
        else {
            continue;
        };
        let function = model.function(id(ls, "functionid")?).ok_or_else(|| {
            Error(format!(
                "a level set names function {}, which the model does not define as an implicit function",
                ls.attribute("functionid").unwrap_or("?")
            ))
        })?;
        let channel = ls.attribute("channel").ok_or_else(|| Error("a level set has no `channel`".into()))?;
        let mut domain = BuildMesh::default();
        model.add_object(id(ls, "meshid")?, &IDENTITY, 0, &mut domain)?;
        if domain.positions.is_empty() {
            return err("a level set's evaluation mesh has no vertices");
        }
        let mut b = Aabb::EMPTY;
        for p in &domain.positions {
            b = b.union(&Aabb { min: *p, max: *p });
        }
        let bbox_only = matches!(ls.attribute("meshbboxonly"), Some("true") | Some("1"));
        let is_box = domain.positions.iter().all(|p| (0..3).all(|a| p[a] == b.min[a] || p[a] == b.max[a]));
        if !bbox_only && !is_box {
            return err(
                "a level set is cut by an evaluation mesh that is not a box, which sdfc does not read yet (it reads level sets over their mesh's bounding box)",
            );
        }
        let to_object = inverse(item).ok_or_else(|| Error("a build item's transform has no inverse".into()))?;
        let object_point = apply_expr(&to_object, point, &mut exprs);
        let function_point = apply_expr(&matrix(ls, "transform")?, object_point, &mut exprs);
        let inputs: Vec<String> =
            crate::implicit::refs(function, "in").iter().filter_map(|i| i.attribute("identifier")).map(str::to_string).collect();
        if let Some(other) = inputs.iter().find(|i| *i != "pos") {
            return err(format!("a level set's function takes the input `{other}` besides `pos`"));
        }
        let given = HashMap::from([("pos".to_string(), Value::Vector(function_point))]);
        let outs = reader.outputs(function, &given, &mut exprs, 0)?;
        let value = match outs.get(channel) {
            Some(Value::Scalar(s)) => *s,
            Some(_) => return err(format!("the level set's channel `{channel}` is not a scalar")),
            None => return err(format!("the level set's function has no output `{channel}`")),
        };
        // Nothing outside the evaluation box: the box's distance at the object's point.
        let arena = SymArena::new(std::mem::take(&mut exprs));
        let o = object_point.map(|e| arena.sym(e));
        let centre: [f64; 3] = std::array::from_fn(|a| (b.min[a] + b.max[a]) / 2.0);
        let half: [Sym<'_>; 3] = std::array::from_fn(|a| arena.constant((b.max[a] - b.min[a]) / 2.0));
        let local: [Sym<'_>; 3] = std::array::from_fn(|a| o[a] - centre[a]);
        let cut = arena.sym(value).max(math::sd_box(local, half, arena.constant(0.0))).id;
        exprs = arena.exprs.into_inner();
        distance = Some(match distance {
            None => cut,
            Some(d) => exprs.binary(sdfc_ir::expr::Binary::Min, d, cut),
        });
        // The box in build coordinates: its corners placed.
        for k in 0..8 {
            let corner = [0, 1, 2].map(|a| if k >> a & 1 == 0 { b.min[a] } else { b.max[a] });
            let p = apply(item, corner);
            bounds = bounds.union(&Aabb { min: p, max: p });
        }
    }
    let Some(distance) = distance else { return err("the model's build holds no level set") };
    Ok(ImportedField::new(path, exprs, distance, bounds))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(resources: &str, build: &str) -> String {
        format!("<model xmlns=\"{}\" unit=\"millimeter\"><resources>{resources}</resources><build>{build}</build></model>", ns::CORE)
    }

    const TRIANGLE: &str = "<mesh><vertices><vertex x=\"0\" y=\"0\" z=\"0\"/><vertex x=\"1\" y=\"0\" z=\"0\"/><vertex x=\"0\" y=\"1\" z=\"0\"/></vertices><triangles><triangle v1=\"0\" v2=\"1\" v3=\"2\"/></triangles></mesh>";

    fn read(text: &str) -> Result<BuildMesh, Error> {
        let doc = parse(text)?;
        Model::of(&doc)?.build_mesh()
    }

    #[test]
    fn a_placed_mesh_reads_back() {
        let text = model(&format!("<object id=\"1\">{TRIANGLE}</object>"), "<item objectid=\"1\" transform=\"1 0 0 0 1 0 0 0 1 5 0 0\"/>");
        let mesh = read(&text).unwrap();
        assert_eq!(mesh.triangles, vec![[0, 1, 2]]);
        assert_eq!(mesh.positions[1], [6.0, 0.0, 0.0]);
        assert_eq!(mesh.colors, vec![None]);
        // A colour group: the object's colour, and a triangle's own.
        let group = format!(
            "<m:colorgroup xmlns:m=\"{}\" id=\"5\"><m:color color=\"#102030\"/><m:color color=\"#A0B0C080\"/></m:colorgroup>",
            ns::MATERIAL
        );
        let two = TRIANGLE.replace("</triangles>", "<triangle v1=\"0\" v2=\"2\" v3=\"1\" p1=\"1\"/></triangles>");
        let text = model(&format!("{group}<object id=\"1\" pid=\"5\" pindex=\"0\">{two}</object>"), "<item objectid=\"1\"/>");
        assert_eq!(read(&text).unwrap().colors, vec![Some([0x10, 0x20, 0x30, 255]), Some([0xa0, 0xb0, 0xc0, 0x80])]);
    }

    /// An expression written as a procedural package reads back as the same expression's value,
    /// cut to the box; its inverse trigonometry under both names.
    #[test]
    fn a_written_level_set_reads_back() {
        use sdfc_ir::expr::{Binary, Unary};
        let mut exprs = Exprs::default();
        let p = [0, 1, 2].map(|i| exprs.point(i));
        let a = exprs.binary(Binary::Atan2, p[2], p[0]);
        let s = exprs.unary(Unary::Sin, a);
        let r = exprs.mul(p[1], p[1]);
        let d = exprs.add(s, r);
        let half = exprs.constant(0.5);
        let d = exprs.sub(d, half);
        let scene = sdfc_ir::as_expr::SceneExpr { exprs, distance: d, color: None };
        let bounds = Aabb { min: [-2.0; 3], max: [2.0; 3] };
        let bytes = crate::write::implicit_package(&scene, &bounds, Unit::Millimeter, "t").unwrap();
        let field = level_set(&bytes, "t.3mf").unwrap();
        assert_eq!(field.bounds.min, bounds.min);
        for k in 0..50 {
            let t = k as f64 * 0.37;
            let q = [t.sin() * 1.5, t.cos(), (t * 0.7).sin()];
            let env = sdfc_ir::EvalEnv { point: q, time: 0.0, params: &[] };
            // Inside the box of side 4: the box's distance is its nearest face's.
            let inside = -q.iter().map(|c| 2.0 - c.abs()).fold(f64::INFINITY, f64::min);
            assert_eq!(field.exprs.eval(field.distance, &env), scene.exprs.eval(d, &env).max(inside), "at {q:?}");
        }
        let text = model_text(&bytes).unwrap().replace("<i:atan2 ", "<i:arctan2 ").replace("</i:atan2>", "</i:arctan2>");
        let renamed = crate::package::package(&text);
        assert!(level_set(&renamed, "t.3mf").is_ok());
    }

    /// Malformed models: each is refused with a sentence that says what is wrong.
    #[test]
    fn malformed_models_say_what_is_wrong() {
        let cases = [
            ("<model", "not well-formed XML"),
            ("<model xmlns=\"urn:other\"/>", "not a 3MF model"),
            (&model("", "").replace("millimeter", "furlong"), "not a 3MF unit"),
            (&model("", "<item objectid=\"7\"/>"), "does not define"),
            (
                &model(&format!("<object id=\"1\">{}</object>", TRIANGLE.replace("v3=\"2\"", "v3=\"9\"")), "<item objectid=\"1\"/>"),
                "vertex 9",
            ),
            (
                &model(&format!("<object id=\"1\">{}</object>", TRIANGLE.replace("x=\"1\"", "x=\"one\"")), "<item objectid=\"1\"/>"),
                "not a number",
            ),
            (
                &model(
                    "<object id=\"1\"><components><component objectid=\"2\"/></components></object><object id=\"2\"><components><component objectid=\"1\"/></components></object>",
                    "<item objectid=\"1\"/>",
                ),
                "cycle",
            ),
            (&model(&format!("<object id=\"1\">{TRIANGLE}</object>"), "<item objectid=\"1\" transform=\"1 2 3\"/>"), "twelve numbers"),
        ];
        for (text, says) in cases {
            let e = read(text).err().unwrap_or_else(|| panic!("{text} is read"));
            assert!(e.0.contains(says), "{text}: {}", e.0);
        }
        for (bytes, says) in
            [(&b"PK\x03\x04 not really"[..], "not a readable zip"), (&crate::package::package("<model/>")[..], "not a 3MF model")]
        {
            let e = build_mesh(bytes).err().unwrap();
            assert!(e.0.contains(says), "{}", e.0);
        }
    }
}
