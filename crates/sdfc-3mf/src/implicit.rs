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

/// The `<i:implicitfunction>` element of resource `id`: input `pos` (a vector), output
/// [`CHANNEL`], the value of `root` at `pos`.
pub fn function_element(exprs: &Exprs, root: ExprId, id: u32, name: &str) -> Result<String, Error> {
    let mut g = Graph { exprs, text: String::new(), refs: HashMap::new(), constants: HashMap::new(), uses_point: false };
    let order = exprs.post_order(&[root], |_| true);
    for (k, &e) in order.iter().enumerate() {
        let r = g.write(e, k)?;
        g.refs.insert(e, r);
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
    let _ = writeln!(out, "   <i:out><i:scalarref identifier=\"{CHANNEL}\" ref=\"{}\"/></i:out>", g.refs[&root]);
    out.push_str("  </i:implicitfunction>\n");
    Ok(out)
}
