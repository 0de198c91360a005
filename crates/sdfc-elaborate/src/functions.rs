//! The built-in functions on numbers and vectors (`abs`, `clamp`, `length`, `cross`, …),
//! component-wise with broadcasting.

use super::{Elaborator, Value};
use sdfc_ir::expr::{Binary, ExprId, Ternary, Unary};
use sdfc_syntax::{Diagnostic, Span};

impl<'a, 'd> Elaborator<'a, 'd> {
    pub(super) fn builtin_fn(&mut self, name: &str, v: &[Value], spans: &[Span], span: Span) -> Value {
        if matches!(name, "noise" | "worley" | "fbm") {
            return self.noise_fn(name, v, spans, span);
        }
        let unary = match name {
            "abs" => Some(Unary::Abs),
            "sign" => Some(Unary::Sign),
            "floor" => Some(Unary::Floor),
            "ceil" => Some(Unary::Ceil),
            "fract" => Some(Unary::Fract),
            "sqrt" => Some(Unary::Sqrt),
            "exp" => Some(Unary::Exp),
            "log" => Some(Unary::Log),
            "sin" => Some(Unary::Sin),
            "cos" => Some(Unary::Cos),
            "tan" => Some(Unary::Tan),
            "asin" => Some(Unary::Asin),
            "acos" => Some(Unary::Acos),
            "atan" => Some(Unary::Atan),
            "radians" => Some(Unary::Radians),
            "degrees" => Some(Unary::Degrees),
            _ => None,
        };
        if let Some(op) = unary {
            return match &v[0] {
                Value::Num(x) => Value::Num(self.scene.exprs.unary(op, *x)),
                Value::Vec(xs) => Value::Vec(xs.iter().map(|x| self.scene.exprs.unary(op, *x)).collect()),
                other => self.fn_type_error(name, other, spans[0]),
            };
        }
        let binary = match name {
            "min" => Some(Binary::Min),
            "max" => Some(Binary::Max),
            "pow" => Some(Binary::Pow),
            "atan2" => Some(Binary::Atan2),
            "mod" => Some(Binary::Mod),
            "step" => Some(Binary::Step),
            _ => None,
        };
        if let Some(op) = binary {
            return self.zip(&v[0], &v[1], span, spans[0], spans[1], name, |ex, a, b| ex.binary(op, a, b));
        }
        let ternary = match name {
            "clamp" => Some(Ternary::Clamp),
            "mix" => Some(Ternary::Mix),
            "smoothstep" => Some(Ternary::Smoothstep),
            _ => None,
        };
        if let Some(op) = ternary {
            // Broadcast all three to the widest.
            let width = v.iter().map(|x| if let Value::Vec(c) = x { c.len() } else { 1 }).max().unwrap_or(1);
            let mut cols: Vec<Vec<ExprId>> = vec![];
            for (x, s) in v.iter().zip(spans) {
                match x {
                    Value::Num(e) => cols.push(vec![*e; width]),
                    Value::Vec(c) if c.len() == width => cols.push(c.clone()),
                    other => return self.fn_type_error(name, other, *s),
                }
            }
            let out: Vec<ExprId> = (0..width).map(|i| self.scene.exprs.ternary(op, cols[0][i], cols[1][i], cols[2][i])).collect();
            return if width == 1 { Value::Num(out[0]) } else { Value::Vec(out) };
        }
        let vecs: Vec<Option<Vec<ExprId>>> = v.iter().map(|x| if let Value::Vec(c) = x { Some(c.clone()) } else { None }).collect();
        for (i, vv) in vecs.iter().enumerate() {
            if vv.is_none() {
                return self.fn_type_error(name, &v[i], spans[i]);
            }
        }
        let vecs: Vec<Vec<ExprId>> = vecs.into_iter().map(Option::unwrap).collect();
        if vecs.len() == 2 && vecs[0].len() != vecs[1].len() {
            return self
                .error(Diagnostic::error("type", format!("`{name}` needs two vectors of the same size")).at(span, "mismatched sizes"));
        }
        let ex = &mut self.scene.exprs;
        let dot = |ex: &mut sdfc_ir::expr::Exprs, a: &[ExprId], b: &[ExprId]| {
            let mut acc = ex.constant(0.0);
            for (x, y) in a.iter().zip(b) {
                let m = ex.mul(*x, *y);
                acc = ex.add(acc, m);
            }
            acc
        };
        match name {
            "length" => {
                let d = dot(ex, &vecs[0], &vecs[0]);
                Value::Num(ex.unary(Unary::Sqrt, d))
            }
            "distance" => {
                let diff: Vec<ExprId> = vecs[0].iter().zip(&vecs[1]).map(|(a, b)| ex.sub(*a, *b)).collect();
                let d = dot(ex, &diff, &diff);
                Value::Num(ex.unary(Unary::Sqrt, d))
            }
            "dot" => Value::Num(dot(ex, &vecs[0], &vecs[1])),
            "normalize" => {
                let d = dot(ex, &vecs[0], &vecs[0]);
                let l = ex.unary(Unary::Sqrt, d);
                Value::Vec(vecs[0].iter().map(|x| ex.div(*x, l)).collect())
            }
            "cross" => {
                if vecs[0].len() != 3 {
                    return self.error(Diagnostic::error("type", "`cross` needs two vec3").at(span, "not vec3"));
                }
                let (a, b) = (&vecs[0], &vecs[1]);
                let mut c = vec![];
                for (i, j) in [(1, 2), (2, 0), (0, 1)] {
                    let l = ex.mul(a[i], b[j]);
                    let r = ex.mul(a[j], b[i]);
                    c.push(ex.sub(l, r));
                }
                Value::Vec(c)
            }
            _ => unreachable!("every built-in function is handled"),
        }
    }

    fn fn_type_error(&mut self, name: &str, v: &Value, span: Span) -> Value {
        let t = v.type_name();
        self.error(Diagnostic::error("type", format!("`{name}` does not take {t}")).at(span, format!("this is {t}")))
    }
}

impl<'a, 'd> Elaborator<'a, 'd> {
    /// `noise(p)`, `worley(p)` (`sdfc_ir::noise`) and
    /// `fbm(p, octaves, lacunarity = 2, gain = 0.5) = Σ_{k < octaves} gain^k · noise(lacunarity^k · p)`,
    /// `octaves` a compile-time whole number from 1 to 16.
    fn noise_fn(&mut self, name: &str, v: &[Value], spans: &[Span], span: Span) -> Value {
        let p = match &v[0] {
            Value::Vec(c) if c.len() == 3 => [c[0], c[1], c[2]],
            other => {
                let t = other.type_name();
                return self.error(
                    Diagnostic::error("type", format!("`{name}` takes a vec3 point first, found {t}")).at(spans[0], format!("this is {t}")),
                );
            }
        };
        let op = if name == "worley" { Ternary::Worley } else { Ternary::Noise };
        if name != "fbm" {
            return Value::Num(self.scene.exprs.ternary(op, p[0], p[1], p[2]));
        }
        let Some(octaves) = self.const_num(&v[1], spans[1], "fbm's octaves") else { return Value::Error };
        if octaves.fract() != 0.0 || !(1.0..=16.0).contains(&octaves) {
            return self.error(
                Diagnostic::error("range", format!("fbm's octaves must be a whole number from 1 to 16, found {octaves}"))
                    .at(spans[1], "out of range"),
            );
        }
        let num = |el: &mut Self, i: usize, default: f64| -> Option<ExprId> {
            match v.get(i) {
                None => Some(el.scene.exprs.constant(default)),
                Some(Value::Num(e)) => Some(*e),
                Some(other) => {
                    let t = other.type_name();
                    el.error(
                        Diagnostic::error("type", format!("fbm's {} must be a number, found {t}", ["", "", "lacunarity", "gain"][i]))
                            .at(spans[i], format!("this is {t}")),
                    );
                    None
                }
            }
        };
        let (Some(lacunarity), Some(gain)) = (num(self, 2, 2.0), num(self, 3, 0.5)) else { return Value::Error };
        let _ = span;
        let ex = &mut self.scene.exprs;
        let (mut scale, mut weight, mut sum) = (ex.constant(1.0), ex.constant(1.0), ex.constant(0.0));
        for _ in 0..octaves as usize {
            let q = p.map(|c| ex.mul(c, scale));
            let n = ex.ternary(Ternary::Noise, q[0], q[1], q[2]);
            let term = ex.mul(weight, n);
            sum = ex.add(sum, term);
            scale = ex.mul(scale, lacunarity);
            weight = ex.mul(weight, gain);
        }
        Value::Num(sum)
    }
}
