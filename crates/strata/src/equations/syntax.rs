//! The expression tree the parser produces and the compiler lowers: numbers, names, operators
//! and the built-in functions and constants.

/// A parsed expression with the column where it starts.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Expr {
    pub kind: ExprKind,
    /// 0-based character column of the token that gives this node its meaning (the name, the
    /// operator, the function).
    pub column: usize,
    /// Height of the tree below and including this node (a leaf has 1).
    pub height: usize,
}

/// The kinds of expression nodes.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum ExprKind {
    Number(f64),
    Name(String),
    Negate(Box<Expr>),
    Binary(BinaryOp, Box<Expr>, Box<Expr>),
    Call(Function, Vec<Expr>),
}

impl Expr {
    pub(crate) fn leaf(kind: ExprKind, column: usize) -> Self {
        Self {
            kind,
            column,
            height: 1,
        }
    }

    pub(crate) fn node(kind: ExprKind, column: usize) -> Self {
        let height = 1 + match &kind {
            ExprKind::Number(_) | ExprKind::Name(_) => 0,
            ExprKind::Negate(a) => a.height,
            ExprKind::Binary(_, a, b) => a.height.max(b.height),
            ExprKind::Call(_, args) => args.iter().map(|a| a.height).max().unwrap_or(0),
        };
        Self {
            kind,
            column,
            height,
        }
    }
}

/// Binary operators, including comparisons (which give 1 or 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum BinaryOp {
    Add,
    Subtract,
    Multiply,
    Divide,
    Power,
    Less,
    LessEqual,
    Greater,
    GreaterEqual,
    Equal,
    NotEqual,
}

/// The built-in functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Function {
    Sqrt,
    Exp,
    Ln,
    Log10,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Atan2,
    Sinh,
    Cosh,
    Tanh,
    Abs,
    Min,
    Max,
    Pow,
    Hypot,
    If,
}

impl Function {
    /// Every function, for lookups and messages.
    pub(crate) const ALL: [Function; 20] = [
        Function::Sqrt,
        Function::Exp,
        Function::Ln,
        Function::Log10,
        Function::Sin,
        Function::Cos,
        Function::Tan,
        Function::Asin,
        Function::Acos,
        Function::Atan,
        Function::Atan2,
        Function::Sinh,
        Function::Cosh,
        Function::Tanh,
        Function::Abs,
        Function::Min,
        Function::Max,
        Function::Pow,
        Function::Hypot,
        Function::If,
    ];

    /// The name written in expressions.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::Sqrt => "sqrt",
            Self::Exp => "exp",
            Self::Ln => "ln",
            Self::Log10 => "log10",
            Self::Sin => "sin",
            Self::Cos => "cos",
            Self::Tan => "tan",
            Self::Asin => "asin",
            Self::Acos => "acos",
            Self::Atan => "atan",
            Self::Atan2 => "atan2",
            Self::Sinh => "sinh",
            Self::Cosh => "cosh",
            Self::Tanh => "tanh",
            Self::Abs => "abs",
            Self::Min => "min",
            Self::Max => "max",
            Self::Pow => "pow",
            Self::Hypot => "hypot",
            Self::If => "if",
        }
    }

    /// Number of arguments.
    pub(crate) fn arity(self) -> usize {
        match self {
            Self::Atan2 | Self::Min | Self::Max | Self::Pow | Self::Hypot => 2,
            Self::If => 3,
            _ => 1,
        }
    }

    /// How a call is written, for messages.
    pub(crate) fn signature(self) -> &'static str {
        match self {
            Self::Atan2 => "atan2(y, x)",
            Self::Min => "min(a, b)",
            Self::Max => "max(a, b)",
            Self::Pow => "pow(base, exponent)",
            Self::Hypot => "hypot(a, b)",
            Self::If => "if(condition, value_if_true, value_if_false)",
            _ => "one argument",
        }
    }

    /// The function called `name`.
    pub(crate) fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// The named constants.
pub(crate) const CONSTANTS: [(&str, f64); 2] =
    [("pi", std::f64::consts::PI), ("e", std::f64::consts::E)];

/// Whether `name` is reserved (a function or a constant) and so cannot name a state, input,
/// parameter or `let`.
pub(crate) fn reserved(name: &str) -> Option<&'static str> {
    if Function::from_name(name).is_some() {
        Some("a built-in function")
    } else if CONSTANTS.iter().any(|(c, _)| *c == name) {
        Some("a built-in constant")
    } else {
        None
    }
}

/// The function names, comma-separated, for messages.
pub(crate) fn function_names() -> String {
    Function::ALL.map(Function::name).join(", ")
}
