//! "Did you mean ...?" suggestions and "valid names are ..." lists for diagnostics.

/// Levenshtein distance, bounded work for short identifiers.
fn distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let cost = usize::from(ca != cb);
            cur[j + 1] = (prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The closest candidate, if it is close enough to be a plausible typo.
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    if name.len() > 64 {
        return None;
    }
    let limit = (name.chars().count() / 3).max(1);
    candidates
        .into_iter()
        .filter(|c| c.len() <= 64)
        .map(|c| (distance(name, c), c))
        .filter(|(d, _)| *d <= limit)
        .min()
        .map(|(_, c)| c)
}

/// A hint listing valid names, with a "did you mean" first when one is close.
pub fn hint(name: &str, what: &str, candidates: &[String]) -> Option<String> {
    let mut sorted: Vec<&str> = candidates.iter().map(String::as_str).collect();
    sorted.sort_unstable();
    sorted.dedup();
    if sorted.is_empty() {
        return None;
    }
    let listed = if sorted.len() > 12 {
        format!("{}, ... ({} in all)", sorted[..12].join(", "), sorted.len())
    } else {
        sorted.join(", ")
    };
    Some(match closest(name, sorted.iter().copied()) {
        Some(c) => format!("did you mean `{c}`? valid {what}: {listed}"),
        None => format!("valid {what}: {listed}"),
    })
}
