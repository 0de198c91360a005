//! An expression of the point as the implicit extension's node graph, and a graph back as an
//! expression.
//!
//! Writing: one node per operation of the expression, in an order where every node follows
//! the nodes it reads (nodes are named `n<k>`, constants `c<k>`, and the point's components are
//! the outputs `x`, `y`, `z` of the `decomposevector` node `p` of the input `pos`). An operation
//! with no native node is written as the nodes of its formula: `-a` as `a · -1`, `radians(a)`
//! as `a · (π/180)`, WGSL's `clamp` as `min(max(a, lo), hi)` (the node `clamp` is
//! `max(lo, min(a, hi))`, which differs where `lo > hi`), `mix`, `smoothstep` and `step` by
//! their definitions, a branch as `select`. Noise has no closed form in the extension's nodes
//! and is refused.

use crate::{Error, err};
use sdfc_ir::expr::{Binary, Expr, ExprId, Exprs, Ternary, Unary};
use std::collections::HashMap;
use std::fmt::Write as _;

/// A number as `xs:double` writes it: the shortest text that reads back to the same f64.
pub fn number(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v == f64::INFINITY {
        "INF".into()
    } else if v == f64::NEG_INFINITY {
        "-INF".into()
    } else {
        format!("{v:e}")
    }
}

/// Escapes text for an attribute value.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&apos;"),
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => {}
            c => s.push(c),
        }
    }
    s
}

/// The inverse trigonometric nodes as lib3mf 2.5, the consortium's library, reads and writes
/// them. The specification's schema names them `arcsin`, `arccos`, `arctan` and `arctan2`,
/// which lib3mf drops without a warning; the reader here takes both.
pub const ARCSIN: &str = "asin";
pub const ARCCOS: &str = "acos";
pub const ARCTAN: &str = "atan";
pub const ARCTAN2: &str = "atan2";

/// The output a function exports its scalar under: the `channel` its level set names.
pub const CHANNEL: &str = "distance";

struct Graph<'e> {
    exprs: &'e Exprs,
    text: String,
    /// The reference (`node.output`) of each written expression.
    refs: HashMap<ExprId, String>,
    /// Constant nodes, by the value's bits.
    constants: HashMap<u64, String>,
    uses_point: bool,
}

impl Graph<'_> {
    fn constant(&mut self, v: f64) -> String {
        if let Some(r) = self.constants.get(&v.to_bits()) {
            return r.clone();
        }
        let name = format!("c{}", self.constants.len());
        let _ = writeln!(
            self.text,
            "   <i:constant identifier=\"{name}\" value=\"{}\"><i:out><i:scalar identifier=\"value\"/></i:out></i:constant>",
            number(v)
        );
        let r = format!("{name}.value");
        self.constants.insert(v.to_bits(), r.clone());
        r
    }

    /// A node of `kind` named `name` reading `inputs` (port, reference); its reference.
    fn node(&mut self, kind: &str, name: &str, inputs: &[(&str, &str)]) -> String {
        let _ = write!(self.text, "   <i:{kind} identifier=\"{name}\"><i:in>");
        for (port, r) in inputs {
            let _ = write!(self.text, "<i:scalarref identifier=\"{port}\" ref=\"{r}\"/>");
        }
        let _ = writeln!(self.text, "</i:in><i:out><i:scalar identifier=\"result\"/></i:out></i:{kind}>");
        format!("{name}.result")
    }

    fn write(&mut self, id: ExprId, k: usize) -> Result<String, Error> {
        let r = |g: &Graph<'_>, e: ExprId| g.refs[&e].clone();
        let name = format!("n{k}");
        Ok(match self.exprs.get(id) {
            Expr::Const(v) => self.constant(v),
            Expr::Point(i) => {
                self.uses_point = true;
                format!("p.{}", ["x", "y", "z"][i as usize])
            }
            Expr::Time | Expr::Param(_) => return err("the expression still depends on time or a param"),
            Expr::Unary(op, a) => {
                let a = r(self, a);
                let scaled = |g: &mut Graph<'_>, f: f64| {
                    let c = g.constant(f);
                    g.node("multiplication", &name, &[("A", &a), ("B", &c)])
                };
                match op {
                    Unary::Neg => scaled(self, -1.0),
                    Unary::Radians => scaled(self, std::f64::consts::PI / 180.0),
                    Unary::Degrees => scaled(self, 180.0 / std::f64::consts::PI),
                    _ => {
                        let kind = match op {
                            Unary::Abs => "abs",
                            Unary::Sign => "sign",
                            Unary::Floor => "floor",
                            Unary::Ceil => "ceil",
                            Unary::Fract => "fract",
                            Unary::Sqrt => "sqrt",
                            Unary::Exp => "exp",
                            Unary::Log => "log",
                            Unary::Sin => "sin",
                            Unary::Cos => "cos",
                            Unary::Tan => "tan",
                            Unary::Asin => ARCSIN,
                            Unary::Acos => ARCCOS,
                            Unary::Atan => ARCTAN,
                            Unary::Round => "round",
                            Unary::Neg | Unary::Radians | Unary::Degrees => unreachable!("written above"),
                        };
                        self.node(kind, &name, &[("A", &a)])
                    }
                }
            }
            Expr::Binary(op, a, b) => {
                let (a, b) = (r(self, a), r(self, b));
                match op {
                    // step(edge, x): 0 where x < edge, else 1.
                    Binary::Step => {
                        let (zero, one) = (self.constant(0.0), self.constant(1.0));
                        self.node_select(&name, &b, &a, &zero, &one)
                    }
                    _ => {
                        let kind = match op {
                            Binary::Add => "addition",
                            Binary::Sub => "subtraction",
                            Binary::Mul => "multiplication",
                            Binary::Div => "division",
                            Binary::Mod => "mod",
                            Binary::Min => "min",
                            Binary::Max => "max",
                            Binary::Pow => "pow",
                            Binary::Atan2 => ARCTAN2,
                            Binary::Step => unreachable!("written above"),
                        };
                        self.node(kind, &name, &[("A", &a), ("B", &b)])
                    }
                }
            }
            Expr::Ternary(op, a, b, c) => {
                let (a, b, c) = (r(self, a), r(self, b), r(self, c));
                match op {
                    Ternary::Clamp => {
                        let m = self.node("max", &format!("{name}_max"), &[("A", &a), ("B", &b)]);
                        self.node("min", &name, &[("A", &m), ("B", &c)])
                    }
                    // a + (b - a) · t
                    Ternary::Mix => {
                        let d = self.node("subtraction", &format!("{name}_d"), &[("A", &b), ("B", &a)]);
                        let m = self.node("multiplication", &format!("{name}_m"), &[("A", &d), ("B", &c)]);
                        self.node("addition", &name, &[("A", &a), ("B", &m)])
                    }
                    // t = clamp((x - e0) / (e1 - e0), 0, 1); t · t · (3 - 2t)
                    Ternary::Smoothstep => {
                        let (zero, one, two, three) = (self.constant(0.0), self.constant(1.0), self.constant(2.0), self.constant(3.0));
                        let num = self.node("subtraction", &format!("{name}_n"), &[("A", &c), ("B", &a)]);
                        let den = self.node("subtraction", &format!("{name}_w"), &[("A", &b), ("B", &a)]);
                        let q = self.node("division", &format!("{name}_q"), &[("A", &num), ("B", &den)]);
                        let lo = self.node("max", &format!("{name}_lo"), &[("A", &q), ("B", &zero)]);
                        let t = self.node("min", &format!("{name}_t"), &[("A", &lo), ("B", &one)]);
                        let tt = self.node("multiplication", &format!("{name}_tt"), &[("A", &t), ("B", &t)]);
                        let t2 = self.node("multiplication", &format!("{name}_t2"), &[("A", &two), ("B", &t)]);
                        let s = self.node("subtraction", &format!("{name}_s"), &[("A", &three), ("B", &t2)]);
                        self.node("multiplication", &name, &[("A", &tt), ("B", &s)])
                    }
                    Ternary::Select => {
                        let zero = self.constant(0.0);
                        self.node_select(&name, &a, &zero, &b, &c)
                    }
                    Ternary::Noise | Ternary::Worley => {
                        return err(format!(
                            "`{}` has no formula in the 3MF implicit extension's nodes",
                            if op == Ternary::Noise { "noise" } else { "worley" }
                        ));
                    }
                }
            }
        })
    }

    /// `select`: `c` where `a < b`, else `d`.
    fn node_select(&mut self, name: &str, a: &str, b: &str, c: &str, d: &str) -> String {
        self.node("select", name, &[("A", a), ("B", b), ("C", c), ("D", d)])
    }
}

/// An output of a function written: a scalar or a vector of expressions.
#[derive(Clone, Copy)]
pub enum Output {
    Scalar(ExprId),
    Vector([ExprId; 3]),
}

/// The output a function exports the colour under: the `channel` its volume data's colour names.
pub const COLOR_CHANNEL: &str = "color";

/// The `<i:implicitfunction>` element of resource `id`: input `pos` (a vector), and each of
/// `outputs` (its identifier and its value at `pos`), the nodes they share written once.
pub fn function_element(exprs: &Exprs, outputs: &[(&str, Output)], id: u32, name: &str) -> Result<String, Error> {
    let mut g = Graph { exprs, text: String::new(), refs: HashMap::new(), constants: HashMap::new(), uses_point: false };
    let roots: Vec<ExprId> = outputs
        .iter()
        .flat_map(|(_, o)| match o {
            Output::Scalar(e) => vec![*e],
            Output::Vector(v) => v.to_vec(),
        })
        .collect();
    let order = exprs.post_order(&roots, |_| true);
    for (k, &e) in order.iter().enumerate() {
        let r = g.write(e, k)?;
        g.refs.insert(e, r);
    }
    let mut outs = String::new();
    for (k, (ident, o)) in outputs.iter().enumerate() {
        match o {
            Output::Scalar(e) => {
                let _ = writeln!(outs, "    <i:scalarref identifier=\"{ident}\" ref=\"{}\"/>", g.refs[e]);
            }
            Output::Vector(v) => {
                let name = format!("out{k}");
                let _ = writeln!(
                    g.text,
                    "   <i:composevector identifier=\"{name}\"><i:in><i:scalarref identifier=\"x\" ref=\"{}\"/><i:scalarref identifier=\"y\" ref=\"{}\"/><i:scalarref identifier=\"z\" ref=\"{}\"/></i:in><i:out><i:vector identifier=\"result\"/></i:out></i:composevector>",
                    g.refs[&v[0]], g.refs[&v[1]], g.refs[&v[2]]
                );
                let _ = writeln!(outs, "    <i:vectorref identifier=\"{ident}\" ref=\"{name}.result\"/>");
            }
        }
    }
    let mut out = String::new();
    let _ = writeln!(out, "  <i:implicitfunction id=\"{id}\" displayname=\"{}\">", escape(name));
    let _ = writeln!(out, "   <i:in><i:vector identifier=\"pos\"/></i:in>");
    if g.uses_point {
        let _ = writeln!(
            out,
            "   <i:decomposevector identifier=\"p\"><i:in><i:vectorref identifier=\"A\" ref=\"inputs.pos\"/></i:in><i:out><i:scalar identifier=\"x\"/><i:scalar identifier=\"y\"/><i:scalar identifier=\"z\"/></i:out></i:decomposevector>"
        );
    }
    out.push_str(&g.text);
    let _ = write!(out, "   <i:out>\n{outs}   </i:out>\n");
    out.push_str("  </i:implicitfunction>\n");
    Ok(out)
}

/// A value of a graph being read: a scalar, a vector or a resource id.
#[derive(Clone, Copy, Debug)]
pub enum Value {
    Scalar(ExprId),
    Vector([ExprId; 3]),
    Resource(u32),
}

/// The most function calls deep a graph may nest.
const MAX_CALL_DEPTH: u32 = 32;
/// The most nodes a function may hold.
pub const MAX_NODES: usize = 4_000_000;

/// How a function is read: the model's other functions (for `functioncall`) by id.
pub struct Reader<'m, 'x> {
    pub functions: &'m dyn Fn(u32) -> Option<roxmltree::Node<'x, 'x>>,
}

pub(crate) fn refs<'x>(node: roxmltree::Node<'x, 'x>, section: &str) -> Vec<roxmltree::Node<'x, 'x>> {
    node.children()
        .filter(|c| c.is_element() && c.tag_name().name() == section)
        .flat_map(|s| s.children().filter(|c| c.is_element()))
        .collect()
}

impl Reader<'_, '_> {
    /// The outputs of the function `f` given its inputs, as expressions in `exprs`.
    pub fn outputs(
        &self,
        f: roxmltree::Node<'_, '_>,
        inputs: &HashMap<String, Value>,
        exprs: &mut Exprs,
        depth: u32,
    ) -> Result<HashMap<String, Value>, Error> {
        if depth > MAX_CALL_DEPTH {
            return err(format!("function calls nest deeper than {MAX_CALL_DEPTH} (or call each other in a cycle)"));
        }
        let fname = f.attribute("displayname").or(f.attribute("id")).unwrap_or("?").to_string();
        let nodes: Vec<roxmltree::Node<'_, '_>> =
            f.children().filter(|c| c.is_element() && !matches!(c.tag_name().name(), "in" | "out")).collect();
        if nodes.len() > MAX_NODES {
            return err(format!("function {fname} holds more than {MAX_NODES} nodes"));
        }
        let mut by_name: HashMap<&str, usize> = HashMap::new();
        for (k, n) in nodes.iter().enumerate() {
            let id = n
                .attribute("identifier")
                .ok_or_else(|| Error(format!("a `{}` node of function {fname} has no identifier", n.tag_name().name())))?;
            if by_name.insert(id, k).is_some() {
                return err(format!("function {fname} has two nodes named `{id}`"));
            }
        }
        // The nodes each node reads, then an order in which each follows them (iteratively:
        // graphs are deep), refusing cycles.
        let reads = |n: roxmltree::Node<'_, '_>| -> Result<Vec<(String, String, String)>, Error> {
            refs(n, "in")
                .into_iter()
                .map(|r| {
                    let port = r.attribute("identifier").unwrap_or("").to_string();
                    let reference =
                        r.attribute("ref").ok_or_else(|| Error(format!("input `{port}` of a node of function {fname} has no `ref`")))?;
                    let (src, out) =
                        reference.split_once('.').ok_or_else(|| Error(format!("`{reference}` is not a reference `node.output`")))?;
                    Ok((port, src.to_string(), out.to_string()))
                })
                .collect()
        };
        let inputs_of: Vec<Vec<(String, String, String)>> = nodes.iter().map(|&n| reads(n)).collect::<Result<_, _>>()?;
        let outs = refs(f, "out");
        let mut values: HashMap<(String, String), Value> = inputs.iter().map(|(k, v)| (("inputs".to_string(), k.clone()), *v)).collect();
        let mut state = vec![0u8; nodes.len()]; // 0 new, 1 open, 2 done
        for o in &outs {
            let reference = o.attribute("ref").ok_or_else(|| Error(format!("an output of function {fname} has no `ref`")))?;
            let (src, _) = reference.split_once('.').ok_or_else(|| Error(format!("`{reference}` is not a reference `node.output`")))?;
            if src == "inputs" {
                continue;
            }
            let root =
                *by_name.get(src).ok_or_else(|| Error(format!("function {fname} refers to node `{src}`, which it does not hold")))?;
            let mut stack = vec![(root, false)];
            while let Some((k, expanded)) = stack.pop() {
                if expanded {
                    let outputs = self.node(nodes[k], &inputs_of[k], &values, exprs, depth, &fname)?;
                    let name = nodes[k].attribute("identifier").unwrap_or_default().to_string();
                    for (out, v) in outputs {
                        values.insert((name.clone(), out), v);
                    }
                    state[k] = 2;
                    continue;
                }
                match state[k] {
                    2 => continue,
                    1 => {
                        return err(format!(
                            "the graph of function {fname} has a cycle through node `{}`",
                            nodes[k].attribute("identifier").unwrap_or("?")
                        ));
                    }
                    _ => {}
                }
                state[k] = 1;
                stack.push((k, true));
                for (_, src, _) in &inputs_of[k] {
                    if src == "inputs" {
                        continue;
                    }
                    let j = *by_name
                        .get(src.as_str())
                        .ok_or_else(|| Error(format!("function {fname} refers to node `{src}`, which it does not hold")))?;
                    match state[j] {
                        2 => {}
                        1 => return err(format!("the graph of function {fname} has a cycle through node `{src}`")),
                        _ => stack.push((j, false)),
                    }
                }
            }
        }
        let mut result = HashMap::new();
        for o in &outs {
            let reference = o.attribute("ref").unwrap_or_default();
            let (src, out) = reference.split_once('.').unwrap_or_default();
            let v = values
                .get(&(src.to_string(), out.to_string()))
                .ok_or_else(|| Error(format!("function {fname}'s output refers to `{reference}`, which no node gives")))?;
            result.insert(o.attribute("identifier").unwrap_or_default().to_string(), *v);
        }
        Ok(result)
    }

    #[allow(clippy::too_many_arguments)]
    fn node(
        &self,
        n: roxmltree::Node<'_, '_>,
        reads: &[(String, String, String)],
        values: &HashMap<(String, String), Value>,
        exprs: &mut Exprs,
        depth: u32,
        fname: &str,
    ) -> Result<Vec<(String, Value)>, Error> {
        let kind = n.tag_name().name();
        let ident = n.attribute("identifier").unwrap_or("?");
        let mut input: HashMap<&str, Value> = HashMap::new();
        for (port, src, out) in reads {
            let v = values
                .get(&(src.clone(), out.clone()))
                .ok_or_else(|| Error(format!("node `{ident}` of function {fname} reads `{src}.{out}`, which no node gives")))?;
            input.insert(port.as_str(), *v);
        }
        let get = |port: &str| {
            input.get(port).copied().ok_or_else(|| Error(format!("node `{ident}` ({kind}) of function {fname} has no input `{port}`")))
        };
        let attr = |name: &str| -> Result<f64, Error> {
            let t = n.attribute(name).ok_or_else(|| Error(format!("node `{ident}` ({kind}) has no `{name}`")))?;
            match t.trim() {
                "INF" | "+INF" => Ok(f64::INFINITY),
                "-INF" => Ok(f64::NEG_INFINITY),
                t => t.parse().map_err(|_| Error(format!("`{name}` of node `{ident}` is not a number: `{t}`"))),
            }
        };
        let result = |v: Value| Ok(vec![("result".to_string(), v)]);
        let scalar = |v: Value, port: &str| match v {
            Value::Scalar(s) => Ok(s),
            _ => err(format!("input `{port}` of node `{ident}` ({kind}) must be a scalar")),
        };
        let vector = |v: Value, port: &str| match v {
            Value::Vector(s) => Ok(s),
            _ => err(format!("input `{port}` of node `{ident}` ({kind}) must be a vector")),
        };
        // Scalars and vectors alike, component by component.
        let each =
            |exprs: &mut Exprs, ports: &[&str], f: &dyn Fn(&mut Exprs, &[ExprId]) -> ExprId| -> Result<Vec<(String, Value)>, Error> {
                let vs: Vec<Value> = ports.iter().map(|p| get(p)).collect::<Result<_, _>>()?;
                if vs.iter().all(|v| matches!(v, Value::Scalar(_))) {
                    let a: Vec<ExprId> = vs.iter().map(|v| if let Value::Scalar(s) = v { *s } else { unreachable!() }).collect();
                    return result(Value::Scalar(f(exprs, &a)));
                }
                if vs.iter().all(|v| matches!(v, Value::Vector(_))) {
                    let mut out = [ExprId(0); 3];
                    for (c, slot) in out.iter_mut().enumerate() {
                        let a: Vec<ExprId> = vs.iter().map(|v| if let Value::Vector(s) = v { s[c] } else { unreachable!() }).collect();
                        *slot = f(exprs, &a);
                    }
                    return result(Value::Vector(out));
                }
                err(format!("the inputs of node `{ident}` ({kind}) must all be scalars or all vectors"))
            };
        let un = |op: Unary| move |e: &mut Exprs, a: &[ExprId]| e.unary(op, a[0]);
        let bin = |op: Binary| move |e: &mut Exprs, a: &[ExprId]| e.binary(op, a[0], a[1]);
        match kind {
            "constant" => Ok(vec![("value".to_string(), Value::Scalar(exprs.constant(attr("value")?)))]),
            "constvec" => {
                let v = [attr("x")?, attr("y")?, attr("z")?].map(|c| exprs.constant(c));
                Ok(vec![("vector".to_string(), Value::Vector(v))])
            }
            "constresourceid" => {
                let t =
                    n.attribute("value").or(n.attribute("resourceid")).ok_or_else(|| Error(format!("node `{ident}` has no `value`")))?;
                let id: u32 = t.trim().parse().map_err(|_| Error(format!("`{t}` of node `{ident}` is not a resource id")))?;
                Ok(vec![("value".to_string(), Value::Resource(id))])
            }
            "composevector" => result(Value::Vector([scalar(get("x")?, "x")?, scalar(get("y")?, "y")?, scalar(get("z")?, "z")?])),
            "vectorfromscalar" => {
                let a = scalar(get("A")?, "A")?;
                result(Value::Vector([a; 3]))
            }
            "decomposevector" => {
                let v = vector(get("A")?, "A")?;
                Ok(["x", "y", "z"].iter().zip(v).map(|(k, c)| (k.to_string(), Value::Scalar(c))).collect())
            }
            "length" => {
                let v = vector(get("A")?, "A")?;
                let sq: Vec<ExprId> = v.iter().map(|&c| exprs.mul(c, c)).collect();
                let s = exprs.add(sq[0], sq[1]);
                let s = exprs.add(s, sq[2]);
                result(Value::Scalar(exprs.unary(Unary::Sqrt, s)))
            }
            "dot" => {
                let (a, b) = (vector(get("A")?, "A")?, vector(get("B")?, "B")?);
                let m: Vec<ExprId> = (0..3).map(|c| exprs.mul(a[c], b[c])).collect();
                let s = exprs.add(m[0], m[1]);
                result(Value::Scalar(exprs.add(s, m[2])))
            }
            "cross" => {
                let (a, b) = (vector(get("A")?, "A")?, vector(get("B")?, "B")?);
                let mut c = [ExprId(0); 3];
                for (i, slot) in c.iter_mut().enumerate() {
                    let (j, k) = ((i + 1) % 3, (i + 2) % 3);
                    let (l, r) = (exprs.mul(a[j], b[k]), exprs.mul(a[k], b[j]));
                    *slot = exprs.sub(l, r);
                }
                result(Value::Vector(c))
            }
            "addition" => each(exprs, &["A", "B"], &bin(Binary::Add)),
            "subtraction" => each(exprs, &["A", "B"], &bin(Binary::Sub)),
            "multiplication" => each(exprs, &["A", "B"], &bin(Binary::Mul)),
            "division" => each(exprs, &["A", "B"], &bin(Binary::Div)),
            "min" => each(exprs, &["A", "B"], &bin(Binary::Min)),
            "max" => each(exprs, &["A", "B"], &bin(Binary::Max)),
            "pow" => each(exprs, &["A", "B"], &bin(Binary::Pow)),
            "mod" => each(exprs, &["A", "B"], &bin(Binary::Mod)),
            "atan2" | "arctan2" => each(exprs, &["A", "B"], &bin(Binary::Atan2)),
            // A - B · trunc(A / B), trunc(q) = q < 0 ? ceil(q) : floor(q)
            "fmod" => each(exprs, &["A", "B"], &|e, a| {
                let q = e.div(a[0], a[1]);
                let (c, f) = (e.unary(Unary::Ceil, q), e.unary(Unary::Floor, q));
                let t = e.ternary(Ternary::Select, q, c, f);
                let m = e.mul(a[1], t);
                e.sub(a[0], m)
            }),
            "abs" => each(exprs, &["A"], &un(Unary::Abs)),
            "sqrt" => each(exprs, &["A"], &un(Unary::Sqrt)),
            "exp" => each(exprs, &["A"], &un(Unary::Exp)),
            "log" => each(exprs, &["A"], &un(Unary::Log)),
            "log2" | "log10" => {
                let base: f64 = if kind == "log2" { std::f64::consts::LN_2 } else { std::f64::consts::LN_10 };
                each(exprs, &["A"], &move |e, a| {
                    let l = e.unary(Unary::Log, a[0]);
                    let k = e.constant(1.0 / base);
                    e.mul(l, k)
                })
            }
            "sin" => each(exprs, &["A"], &un(Unary::Sin)),
            "cos" => each(exprs, &["A"], &un(Unary::Cos)),
            "tan" => each(exprs, &["A"], &un(Unary::Tan)),
            "asin" | "arcsin" => each(exprs, &["A"], &un(Unary::Asin)),
            "acos" | "arccos" => each(exprs, &["A"], &un(Unary::Acos)),
            "atan" | "arctan" => each(exprs, &["A"], &un(Unary::Atan)),
            // (e^x ± e^-x) / 2 and their quotient
            "sinh" | "cosh" | "tanh" => {
                let which = kind.to_string();
                each(exprs, &["A"], &move |e, a| {
                    let p = e.unary(Unary::Exp, a[0]);
                    let na = e.neg(a[0]);
                    let m = e.unary(Unary::Exp, na);
                    let (s, c) = (e.sub(p, m), e.add(p, m));
                    let half = e.constant(0.5);
                    match which.as_str() {
                        "sinh" => e.mul(s, half),
                        "cosh" => e.mul(c, half),
                        _ => e.div(s, c),
                    }
                })
            }
            "round" => each(exprs, &["A"], &un(Unary::Round)),
            "ceil" => each(exprs, &["A"], &un(Unary::Ceil)),
            "floor" => each(exprs, &["A"], &un(Unary::Floor)),
            "sign" => each(exprs, &["A"], &un(Unary::Sign)),
            "fract" => each(exprs, &["A"], &un(Unary::Fract)),
            // A < B ? C : D
            "select" => each(exprs, &["A", "B", "C", "D"], &|e, a| {
                let s = e.sub(a[0], a[1]);
                e.ternary(Ternary::Select, s, a[2], a[3])
            }),
            // max(min, min(A, max))
            "clamp" => each(exprs, &["A", "min", "max"], &|e, a| {
                let m = e.binary(Binary::Min, a[0], a[2]);
                e.binary(Binary::Max, a[1], m)
            }),
            "functioncall" => {
                let Value::Resource(id) = get("functionID")? else {
                    return err(format!("`functionID` of node `{ident}` must be a resource id"));
                };
                let called = (self.functions)(id)
                    .ok_or_else(|| Error(format!("node `{ident}` calls function {id}, which the model does not define")))?;
                let args: HashMap<String, Value> =
                    input.iter().filter(|(k, _)| **k != "functionID").map(|(k, v)| (k.to_string(), *v)).collect();
                let outs = self.outputs(called, &args, exprs, depth + 1)?;
                Ok(outs.into_iter().collect())
            }
            "mesh" | "unsignedmesh" => err(format!(
                "node `{ident}` of function {fname} measures the distance to a mesh, which sdfc does not read in a level set yet"
            )),
            other => err(format!(
                "node `{ident}` of function {fname} is a `{other}`, a node sdfc does not read (it reads the scalar and vector nodes, not matrices)"
            )),
        }
    }
}
