//! The abstract syntax tree of one `.sdf` file, with byte spans.
//!
//! The AST is what the user wrote, nothing resolved: names are strings, calls are calls. It keeps
//! enough shape to report errors at the right place; meaning is given by `sdfc-ir`.

use crate::span::{Span, Spanned};

pub type Ident = Spanned<String>;

#[derive(Clone, Debug, PartialEq, Default)]
pub struct File {
    pub items: Vec<Item>,
    /// Names of `let`, `fn`, `param` and `material` items written at the top level whose
    /// definitions did not parse: their uses are not reported again as unknown names.
    pub unparsed_names: Vec<String>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    pub kind: ItemKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ItemKind {
    Import {
        path: Spanned<String>,
    },
    Let {
        name: Ident,
        value: Expr,
    },
    Param {
        name: Ident,
        default: Expr,
        min: Expr,
        max: Expr,
    },
    Fn {
        name: Ident,
        params: Vec<FnParam>,
        body: Expr,
    },
    Material {
        name: Ident,
        fields: Vec<Setting>,
    },
    Camera {
        fields: Vec<Setting>,
    },
    Light {
        fields: Vec<Setting>,
    },
    Render {
        fields: Vec<Setting>,
    },
    /// `sky { … }`: `sky` is a name, not a keyword, so it is an item only at the top level.
    Sky {
        fields: Vec<Setting>,
    },
    /// `volume { … }`: a participating medium (fog, cloud); like `sky`, a name elsewhere.
    Volume {
        fields: Vec<Setting>,
    },
    Scene {
        body: Block,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct FnParam {
    pub name: Ident,
    pub default: Option<Expr>,
}

/// `key: value` in a settings block.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    pub key: Ident,
    pub value: Expr,
}

/// The contents of `{ … }` after `scene`, `union`, `for`, `field`, ….
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    pub items: Vec<BlockItem>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum BlockItem {
    Let { name: Ident, value: Expr },
    For { var: Ident, start: Expr, end: Expr, body: Block, span: Span },
    Expr(Expr),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Mod,
    /// `|`: shape union.
    Union,
    /// `&`: shape intersection.
    Intersect,
}

impl BinOp {
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Mod => "%",
            BinOp::Union => "|",
            BinOp::Intersect => "&",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Arg {
    pub name: Option<Ident>,
    pub value: Expr,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    Number(f64),
    Bool(bool),
    /// `#rgb` / `#rrggbb`, already converted to linear RGB.
    Color([f64; 3]),
    Vector(Vec<Expr>),
    /// `"text"`: only a path, the argument of `mesh("part.stl")`.
    Str(String),
    Name(String),
    Neg(Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `name(args) { block }`; `args` is `None` without parentheses (`union { … }`).
    Call {
        callee: Ident,
        args: Option<Vec<Arg>>,
        block: Option<Block>,
    },
    /// `receiver.name(args)`.
    Method {
        receiver: Box<Expr>,
        name: Ident,
        args: Vec<Arg>,
    },
    /// `receiver.name` without arguments: a swizzle.
    Member {
        receiver: Box<Expr>,
        name: Ident,
    },
    /// Stands in for an expression that did not parse; its error is already reported.
    Error,
}
