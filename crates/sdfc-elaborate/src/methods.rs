//! Shape methods (contract §7): transforms, modifiers, `.displace`, `.material` and `.color`.

use super::names::method_arg_sees_point;
use super::{Elaborator, Value};
use sdfc_ir::builtins;
use sdfc_ir::expr::{ExprId, Unary};
use sdfc_ir::scene::*;
use sdfc_ir::warp::WarpKind;
use sdfc_syntax::ast;
use sdfc_syntax::diagnostic::did_you_mean;
use sdfc_syntax::{Diagnostic, Span};

impl<'a, 'd> Elaborator<'a, 'd> {
    pub(super) fn method(&mut self, recv: Value, recv_span: Span, name: &ast::Ident, args: &[ast::Arg], span: Span) -> Value {
        let Some(sig) = builtins::method(&name.node) else {
            let mut d = Diagnostic::error("unknown-name", format!("unknown method `.{}`", name.node)).at(name.span, "not a method");
            if let Some(s) = did_you_mean(&name.node, builtins::METHODS.iter().map(|m| m.name)) {
                d = d.note(format!("help: did you mean `.{s}`?"));
            }
            return self.error(d);
        };
        // A colour may be a texture: it sees `p`, in the coordinates of the shape it colours.
        let mut values = vec![];
        for (i, a) in args.iter().enumerate() {
            let point = method_arg_sees_point(sig.name, i, a);
            values.push(if point { self.with_point(|el| el.expr(&a.value)) } else { self.expr(&a.value) });
        }
        match recv {
            Value::Shape(_) if matches!(sig.name, "extrude" | "revolve") => self.error(
                Diagnostic::error("type", format!("`.{}` lifts a profile into a solid, but this is already a shape", sig.name))
                    .at(name.span, "profile method")
                    .with(recv_span, "this is a 3D shape")
                    .note("help: profiles are `circle`, `rectangle` and `segment` and their combinations"),
            ),
            Value::Shape(child) => self.method_on(sig, child, args, values, span),
            Value::Profile(_) if !builtins::PROFILE_METHODS.contains(&sig.name) => self.error(
                Diagnostic::error("type", format!("`.{}` does not apply to a profile", sig.name))
                    .at(name.span, "not a profile method")
                    .with(recv_span, "this is a 2D profile")
                    .note("help: a profile takes `.translate`, `.rotate`, `.scale`, `.mirror`, `.round` and `.onion`; lift it into a solid with `.extrude(height)` or `.revolve(offset)` first"),
            ),
            Value::Profile(child) => self.profile_method(sig, child, args, values, span),
            // The receiver's error is reported; the arguments' own mistakes are independent
            // ones, checked on a stand-in receiver.
            Value::Error if matches!(sig.name, "extrude" | "revolve") => Value::Error,
            Value::Error => {
                let stand_in = self.push_node(NodeKind::Empty, span);
                self.method_on(sig, stand_in, args, values, span);
                Value::Error
            }
            other => {
                let t = other.type_name();
                self.error(
                    Diagnostic::error("type", format!("`.{}` is a shape method, but this is {t}", name.node))
                        .at(name.span, "shape method")
                        .with(recv_span, format!("this is {t}")),
                )
            }
        }
    }

    fn method_on(&mut self, sig: &'static builtins::Signature, child: NodeId, args: &[ast::Arg], values: Vec<Value>, span: Span) -> Value {
        let what = format!(".{}", sig.name);
        let Some(b) = self.bind_builtin(&what, sig.params, true, args, values, span) else { return Value::Error };
        if let Some(kind) = WarpKind::by_name(sig.name) {
            return match self.warp(kind, b, child, span) {
                Some(node) => Value::Shape(node),
                None => Value::Error,
            };
        }
        let arg = |i: usize| b[i].clone();
        let transform = |el: &mut Self, t: Transform| Value::Shape(el.push_node(NodeKind::Transform { transform: t, child }, span));
        match sig.name {
            "translate" => {
                let (v, s) = arg(0).unwrap();
                let Some(v) = self.to_vec3(&v, s) else { return Value::Error };
                transform(self, Transform::Translate(v))
            }
            "rotate" => {
                let (v, s) = arg(0).unwrap();
                let m = match arg(1) {
                    Some((axis, axs)) => {
                        let Some(angle) = self.to_num(&v, s) else { return Value::Error };
                        let Some(axis) = self.to_vec3(&axis, axs) else { return Value::Error };
                        if let Some(c) = axis.iter().map(|x| self.scene.exprs.as_const(*x)).collect::<Option<Vec<_>>>()
                            && c.iter().all(|x| *x == 0.0)
                        {
                            return self.error(Diagnostic::error("range", "a rotation axis must not be zero").at(axs, "zero axis"));
                        }
                        axis_angle(&mut self.scene.exprs, angle, axis)
                    }
                    None => match &v {
                        Value::Vec(c) if c.len() == 3 => euler(&mut self.scene.exprs, [c[0], c[1], c[2]]),
                        Value::Error => return Value::Error,
                        other => {
                            let t = other.type_name();
                            return self.error(
                                Diagnostic::error("type", format!("`.rotate` takes a vec3 of angles, or an angle and `axis:`, found {t}"))
                                    .at(s, format!("this is {t}"))
                                    .note("help: `.rotate([0, 45, 0])` or `.rotate(45, axis: [0, 1, 0])`"),
                            );
                        }
                    },
                };
                transform(self, Transform::Rotate(m))
            }
            "scale" => {
                let (v, s) = arg(0).unwrap();
                match v {
                    Value::Num(x) => {
                        if let Some(c) = self.scene.exprs.as_const(x)
                            && c <= 0.0
                        {
                            return self
                                .error(Diagnostic::error("range", format!("a scale must be positive, found {c}")).at(s, "not positive"));
                        }
                        transform(self, Transform::Scale(x))
                    }
                    Value::Vec(ref c) if c.len() == 3 => {
                        for x in c {
                            if let Some(k) = self.scene.exprs.as_const(*x)
                                && k <= 0.0
                            {
                                return self.error(
                                    Diagnostic::error("range", format!("a scale must be positive, found {k}")).at(s, "not positive"),
                                );
                            }
                        }
                        let all_same = c.iter().all(|x| *x == c[0]);
                        if all_same {
                            transform(self, Transform::Scale(c[0]))
                        } else {
                            transform(self, Transform::ScaleVec([c[0], c[1], c[2]]))
                        }
                    }
                    Value::Error => Value::Error,
                    other => {
                        let t = other.type_name();
                        self.error(
                            Diagnostic::error("type", format!("`.scale` takes a number or a vec3, found {t}"))
                                .at(s, format!("this is {t}")),
                        )
                    }
                }
            }
            "round" | "onion" => {
                let (v, s) = arg(0).unwrap();
                let Some(k) = self.to_num(&v, s) else { return Value::Error };
                if sig.name == "round" {
                    Value::Shape(self.push_node(NodeKind::Round { radius: k, child }, span))
                } else {
                    Value::Shape(self.push_node(NodeKind::Onion { thickness: k, child }, span))
                }
            }
            "displace" => {
                let (v, s) = arg(0).unwrap();
                let Some(expr) = self.to_num(&v, s) else { return Value::Error };
                let (lv, ls) = arg(1).unwrap();
                let Some(l) = self.const_num(&lv, ls, "a displacement's lipschitz bound") else { return Value::Error };
                if l < 0.0 {
                    return self.error(Diagnostic::error("range", "lipschitz must not be negative").at(ls, "negative"));
                }
                Value::Shape(self.push_node(NodeKind::Displace { expr, lipschitz: l, child }, span))
            }
            "material" => {
                let (v, s) = arg(0).unwrap();
                match v {
                    Value::Material(m) => Value::Shape(self.push_node(NodeKind::Material { material: m, child }, span)),
                    Value::Error => Value::Error,
                    other => {
                        let t = other.type_name();
                        self.error(
                            Diagnostic::error("type", format!("`.material` takes the name of a `material`, found {t}"))
                                .at(s, format!("this is {t}"))
                                .note("help: declare one with `material gold { color: #ffcc44 }`, or use `.color(c)`"),
                        )
                    }
                }
            }
            "color" => {
                let (v, s) = arg(0).unwrap();
                let Some(id) = self.color_material(&v, s) else { return Value::Error };
                Value::Shape(self.push_node(NodeKind::Material { material: id, child }, span))
            }
            "extrude" => unreachable!("profile methods are refused on shapes before binding"),
            _ => unreachable!("every method in the table is handled"),
        }
    }
}

impl<'a, 'd> Elaborator<'a, 'd> {
    /// A method on a profile (contract §5b): the 2D transforms, as the 3D ones in the XY plane
    /// (a profile is the same at every `z`), and `.extrude` and `.revolve`, which make solids.
    fn profile_method(
        &mut self,
        sig: &'static builtins::Signature,
        child: NodeId,
        args: &[ast::Arg],
        values: Vec<Value>,
        span: Span,
    ) -> Value {
        let what = format!(".{}", sig.name);
        let Some(b) = self.bind_builtin(&what, sig.params, true, args, values, span) else { return Value::Error };
        let (v, s) = b[0].clone().expect("every profile method's first parameter is required or has a default");
        let zero = self.scene.exprs.constant(0.0);
        let profile = |el: &mut Self, kind: NodeKind| Value::Profile(el.push_node(kind, span));
        let transform = |el: &mut Self, t: Transform| profile(el, NodeKind::Transform { transform: t, child });
        match sig.name {
            "translate" => {
                let Some([x, y]) = self.to_vec2(&v, s) else { return Value::Error };
                transform(self, Transform::Translate([x, y, zero]))
            }
            "rotate" => {
                if let Some((_, axs)) = b[1].clone() {
                    return self.error(
                        Diagnostic::error("arguments", "a profile turns in its plane: `.rotate(angle)` takes no axis")
                            .at(axs, "no axis for a profile"),
                    );
                }
                let angle = match v {
                    Value::Num(a) => a,
                    Value::Error => return Value::Error,
                    other => {
                        let t = other.type_name();
                        return self.error(
                            Diagnostic::error("type", format!("a profile's `.rotate` takes one angle in degrees, found {t}"))
                                .at(s, format!("this is {t}"))
                                .note("help: `.rotate(30)` turns a profile counter-clockwise by 30 degrees"),
                        );
                    }
                };
                let m = euler(&mut self.scene.exprs, [zero, zero, angle]);
                transform(self, Transform::Rotate(m))
            }
            "scale" => match v {
                Value::Num(x) => {
                    if let Some(c) = self.scene.exprs.as_const(x)
                        && c <= 0.0
                    {
                        return self
                            .error(Diagnostic::error("range", format!("a scale must be positive, found {c}")).at(s, "not positive"));
                    }
                    transform(self, Transform::Scale(x))
                }
                Value::Error => Value::Error,
                other => {
                    let t = other.type_name();
                    self.error(
                        Diagnostic::error("type", format!("a profile's `.scale` takes a number, found {t}")).at(s, format!("this is {t}")),
                    )
                }
            },
            "mirror" => {
                let Some([x, y]) = self.to_vec2(&v, s) else { return Value::Error };
                let (Some(x), Some(y)) = (self.scene.exprs.as_const(x), self.scene.exprs.as_const(y)) else {
                    self.runtime_error(s, "a mirror's axes");
                    return Value::Error;
                };
                let args = vec![self.scene.exprs.constant(x), self.scene.exprs.constant(y), zero];
                transform(self, Transform::Warp(Warp { kind: WarpKind::of(&sdfc_ir::warp::mirror::DEF), args }))
            }
            "round" | "onion" => {
                let Some(k) = self.to_num(&v, s) else { return Value::Error };
                if sig.name == "round" {
                    profile(self, NodeKind::Round { radius: k, child })
                } else {
                    profile(self, NodeKind::Onion { thickness: k, child })
                }
            }
            "extrude" => {
                let Some(h) = self.to_num(&v, s) else { return Value::Error };
                let h = match self.scene.exprs.as_const(h) {
                    Some(c) if c < 0.0 => {
                        return self.error(
                            Diagnostic::error("range", format!("an extrusion's height must not be negative, found {c}")).at(s, "negative"),
                        );
                    }
                    Some(_) => h,
                    // A run-time height is taken to 0 where it is negative, as every length is.
                    None => self.scene.exprs.binary(sdfc_ir::expr::Binary::Max, h, zero),
                };
                Value::Shape(self.push_node(NodeKind::Extrude { height: h, child }, span))
            }
            "revolve" => match self.warp(WarpKind::of(&sdfc_ir::warp::revolve::DEF), b, child, span) {
                Some(node) => Value::Shape(node),
                None => Value::Error,
            },
            _ => unreachable!("PROFILE_METHODS lists the methods handled here"),
        }
    }
}

fn cos_sin(ex: &mut sdfc_ir::expr::Exprs, degrees: ExprId) -> (ExprId, ExprId) {
    let r = ex.unary(Unary::Radians, degrees);
    (ex.unary(Unary::Cos, r), ex.unary(Unary::Sin, r))
}

/// `R = Rz(z) · Ry(y) · Rx(x)`: about X first, then the fixed Y, then the fixed Z (contract §7).
fn euler(ex: &mut sdfc_ir::expr::Exprs, a: [ExprId; 3]) -> [ExprId; 9] {
    let zero = ex.constant(0.0);
    let one = ex.constant(1.0);
    let (cx, sx) = cos_sin(ex, a[0]);
    let (cy, sy) = cos_sin(ex, a[1]);
    let (cz, sz) = cos_sin(ex, a[2]);
    let nsx = ex.neg(sx);
    let nsy = ex.neg(sy);
    let nsz = ex.neg(sz);
    let rx = [one, zero, zero, zero, cx, nsx, zero, sx, cx];
    let ry = [cy, zero, sy, zero, one, zero, nsy, zero, cy];
    let rz = [cz, nsz, zero, sz, cz, zero, zero, zero, one];
    let yx = ex.mat3_mul(&ry, &rx);
    ex.mat3_mul(&rz, &yx)
}

/// Rodrigues' rotation by `angle` degrees about `axis` (normalized here).
fn axis_angle(ex: &mut sdfc_ir::expr::Exprs, angle: ExprId, axis: V3) -> [ExprId; 9] {
    let mut l2 = ex.constant(0.0);
    for a in axis {
        let sq = ex.mul(a, a);
        l2 = ex.add(l2, sq);
    }
    let l = ex.unary(Unary::Sqrt, l2);
    let [x, y, z] = axis.map(|a| ex.div(a, l));
    let (c, s) = cos_sin(ex, angle);
    let one = ex.constant(1.0);
    let t = ex.sub(one, c);
    let m = |ex: &mut sdfc_ir::expr::Exprs, a: ExprId, b: ExprId| {
        let ab = ex.mul(a, b);
        ex.mul(t, ab)
    };
    let (txx, tyy, tzz) = (m(ex, x, x), m(ex, y, y), m(ex, z, z));
    let (txy, txz, tyz) = (m(ex, x, y), m(ex, x, z), m(ex, y, z));
    let (sx, sy, sz) = (ex.mul(s, x), ex.mul(s, y), ex.mul(s, z));
    [
        ex.add(txx, c),
        ex.sub(txy, sz),
        ex.add(txz, sy),
        ex.add(txy, sz),
        ex.add(tyy, c),
        ex.sub(tyz, sx),
        ex.sub(txz, sy),
        ex.add(tyz, sx),
        ex.add(tzz, c),
    ]
}

impl<'a, 'd> Elaborator<'a, 'd> {
    /// A warp node from bound arguments: lowered to scalars as a primitive's are
    /// ([`Elaborator::lower_scalars`]) and checked by the warp's definition.
    fn warp(&mut self, kind: WarpKind, bound: Vec<super::bind::Bound>, child: NodeId, span: Span) -> Option<NodeId> {
        let def = kind.def();
        let (args, consts, spans) = self.lower_scalars(&format!("`.{}`", def.name), def.params, bound)?;
        if let Err(problem) = (def.check)(&consts) {
            self.error(Diagnostic::error("range", problem.message).at(spans[problem.param], "here"));
            return None;
        }
        Some(self.push_node(NodeKind::Transform { transform: Transform::Warp(Warp { kind, args }), child }, span))
    }
}
