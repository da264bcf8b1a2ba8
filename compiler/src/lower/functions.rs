//! User functions: `fn sq(x) = x * x` at file level (docs/language.md, "Functions").
//!
//! A call is inlined: the arguments are lowered in the caller's scope, then the body in a scope
//! that holds only those arguments and the constants of the function's file, so a function is
//! pure by construction. Units are checked on the inlined IR, at every call. A body that calls
//! an event function (a memory) or reads `t` is `E0216`; a function that calls itself, directly
//! or not, is `E0215`.

use spinal_grammar::{Code, Diagnostic, Span, ast};

use super::frame::{ConstEntry, ConstState, Frame, Sym};
use super::{Lowerer, Typed};

impl<'a> Lowerer<'a> {
    /// The function `name` visible from `file`: its own first, then those of its imports.
    pub(super) fn find_function(
        &self,
        file: usize,
        name: &str,
    ) -> Option<(usize, &'a ast::Function)> {
        let files = self.files;
        let own = files[file]
            .ast
            .functions
            .iter()
            .find(|f| f.name.name == name);
        if let Some(f) = own {
            return Some((file, f));
        }
        files[file].imports.iter().find_map(|&imp| {
            files[imp]
                .ast
                .functions
                .iter()
                .find(|f| f.name.name == name)
                .map(|f| (imp, f))
        })
    }

    /// Every function visible from `file` (for hints).
    pub(super) fn visible_functions(&self, file: usize) -> Vec<String> {
        let files = self.files;
        std::iter::once(file)
            .chain(files[file].imports.iter().copied())
            .flat_map(|f| files[f].ast.functions.iter().map(|x| x.name.name.clone()))
            .collect()
    }

    /// Lowers a call of the user function `f` (defined in `file`).
    pub(super) fn user_call(
        &mut self,
        fr: &mut Frame<'a>,
        file: usize,
        f: &'a ast::Function,
        args: &'a [ast::Expr],
        span: Span,
    ) -> Typed {
        // Past the size limit nothing more is inlined: a call that calls another twice, nested,
        // would otherwise go on lowering (into nothing) exponentially many bodies.
        if self.too_big {
            return self.poison(span);
        }
        let name = f.name.name.as_str();
        let vals: Vec<Typed> = args.iter().map(|a| self.expr(fr, a)).collect();
        if args.len() != f.params.len() {
            let n = f.params.len();
            let params: Vec<&str> = f.params.iter().map(|p| p.name.as_str()).collect();
            self.error(
                Diagnostic::error(
                    Code::Arity,
                    format!(
                        "`{name}` takes {n} argument{}, found {}",
                        if n == 1 { "" } else { "s" },
                        args.len()
                    ),
                    span,
                )
                .with_secondary(f.name.span, "defined here")
                .with_hint(format!("call it as `{name}({})`", params.join(", "))),
            );
            return self.poison(span);
        }
        if let Some(at) = self.calls.iter().position(|c| *c == name) {
            let mut chain: Vec<&str> = self.calls[at..].to_vec();
            chain.push(name);
            self.error(
                Diagnostic::error(
                    Code::RecursiveFunction,
                    format!("function `{name}` calls itself ({})", chain.join(" → ")),
                    span,
                )
                .with_label_text("called again while it is being inlined")
                .with_secondary(f.name.span, "defined here")
                .with_hint("functions are inlined where they are called, so they cannot recurse; write the recursion as a state"),
            );
            return self.poison(span);
        }
        if vals.iter().any(|t| t.ty.is_none()) {
            return self.poison(span);
        }
        let mut inner = Frame::new(file, fr.prefix.clone(), fr.is_root);
        inner.function = Some(name);
        for stmt in &self.files[file].ast.consts {
            if let ast::StmtKind::Const { name, value } = &stmt.kind {
                let idx = inner.consts.len();
                inner.consts.push(ConstEntry {
                    name: name.name.clone(),
                    expr: value,
                    state: ConstState::Pending,
                });
                inner
                    .syms
                    .insert(name.name.as_str(), (Sym::Const(idx), name.span));
            }
        }
        for (p, v) in f.params.iter().zip(&vals) {
            if f.params.iter().filter(|q| q.name == p.name).count() > 1 {
                self.error(
                    Diagnostic::error(
                        Code::DuplicateName,
                        format!("function `{name}` names its argument `{}` twice", p.name),
                        p.span,
                    )
                    .with_label_text("named twice"),
                );
                return self.poison(span);
            }
            let ty = v.ty.unwrap_or(crate::ir::Ty::Num);
            inner
                .syms
                .insert(p.name.as_str(), (Sym::Arg { id: v.id, ty }, p.span));
        }
        self.calls.push(name);
        let out = self.expr(&mut inner, &f.body);
        self.calls.pop();
        out
    }

    /// `E0216` for something with a memory or the time inside a function body.
    pub(super) fn impure(&mut self, fr: &Frame<'a>, what: &str, span: Span) -> Typed {
        let name = fr.function.unwrap_or("?");
        self.error(
            Diagnostic::error(
                Code::ImpureFunction,
                format!("function `{name}` {what}; a function sees only its arguments"),
                span,
            )
            .with_label_text("not allowed in a function")
            .with_hint(format!(
                "compute it where `{name}` is called and pass it as an argument"
            )),
        );
        self.poison(span)
    }
}
