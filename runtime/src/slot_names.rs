//! The names of a circuit's state slots, built on demand: a state has its path, a delay line's
//! head is `path<head>` and its cell `k` is `path<bufk>`. A delay line is stored once, not once
//! per cell, so a long line costs one entry however many cells it has.

use std::borrow::Cow;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct SlotNames {
    /// The slots named one by one (the tick, then the states), by slot.
    named: Vec<String>,
    /// Delay lines in slot order: (head slot, cells, path).
    lines: Vec<(usize, u32, String)>,
    len: usize,
}

static NONE: SlotNames = SlotNames {
    named: Vec::new(),
    lines: Vec::new(),
    len: 0,
};

impl SlotNames {
    /// Slots `0..named.len()` named by `named`; delay lines follow with [`SlotNames::push_line`].
    pub fn new(named: Vec<String>) -> SlotNames {
        let len = named.len();
        SlotNames {
            named,
            lines: Vec::new(),
            len,
        }
    }

    /// No slots (a circuit that does not expose its state).
    pub fn none() -> &'static SlotNames {
        &NONE
    }

    /// Appends a delay line of `cells` cells after the slots so far; returns its head slot.
    pub fn push_line(&mut self, path: String, cells: u32) -> usize {
        let head = self.len;
        self.lines.push((head, cells, path));
        self.len += 1 + cells as usize;
        head
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The name of slot `slot`, or `None` past the end.
    pub fn get(&self, slot: usize) -> Option<Cow<'_, str>> {
        if let Some(n) = self.named.get(slot) {
            return Some(Cow::Borrowed(n));
        }
        if slot >= self.len {
            return None;
        }
        let i = self.lines.partition_point(|l| l.0 <= slot) - 1;
        let (head, _, path) = &self.lines[i];
        Some(match slot - head {
            0 => Cow::Owned(format!("{path}<head>")),
            k => Cow::Owned(format!("{path}<buf{}>", k - 1)),
        })
    }

    /// The name of `slot`, `?` past the end.
    pub fn name(&self, slot: usize) -> String {
        self.get(slot)
            .map_or_else(|| "?".to_string(), Cow::into_owned)
    }

    /// Every slot's name, in slot order.
    pub fn iter(&self) -> impl Iterator<Item = Cow<'_, str>> + '_ {
        (0..self.len).map(|s| self.get(s).unwrap_or(Cow::Borrowed("?")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_cells_are_named_on_demand() {
        let mut n = SlotNames::new(vec!["<tick>".into(), "x".into()]);
        assert_eq!(n.push_line("h".into(), 3), 2);
        assert_eq!(n.push_line("g".into(), 1_000_000_000), 6);
        assert_eq!(n.len(), 6 + 1 + 1_000_000_000);
        let first: Vec<String> = n.iter().take(7).map(Cow::into_owned).collect();
        assert_eq!(
            first,
            [
                "<tick>", "x", "h<head>", "h<buf0>", "h<buf1>", "h<buf2>", "g<head>"
            ]
        );
        assert_eq!(n.name(7 + 999_999_999), "g<buf999999999>");
        assert_eq!(n.get(n.len()), None);
        assert_eq!(SlotNames::none().len(), 0);
    }
}
