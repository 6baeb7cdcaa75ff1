//! An error and its causes as one line for a process's last words.
//!
//! Our error enums say their cause in their own text (so a log line of `{e}` is
//! whole), and some also return it from `source()`; printing the chain as it is
//! (`{e:#}` of anyhow) would then say the same thing twice. [`chain_text`] joins the
//! chain and leaves out every cause whose text is already said.

use std::error::Error;

/// `e` and its causes joined with `": "`, each cause only if its text is not already
/// part of what came before.
pub fn chain_text(e: &(dyn Error + 'static)) -> String {
    let mut msg = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !msg.contains(&text) {
            msg.push_str(": ");
            msg.push_str(&text);
        }
        cause = c.source();
    }
    msg
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("leaf {0}")]
    struct Leaf(u32);

    #[derive(Debug, thiserror::Error)]
    enum Mid {
        #[error("scene: {0}")]
        Says(#[from] Leaf),
        #[error("arm")]
        Quiet(#[source] Leaf),
    }

    #[test]
    fn each_cause_is_said_once() {
        assert_eq!(chain_text(&Mid::Says(Leaf(33))), "scene: leaf 33");
        assert_eq!(chain_text(&Mid::Quiet(Leaf(2))), "arm: leaf 2");
        assert_eq!(chain_text(&Leaf(1)), "leaf 1");
    }
}
