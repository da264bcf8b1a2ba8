//! "Did you mean ...?" suggestions and "valid names are ..." lists for diagnostics.

pub use spinal_runtime::suggest::closest;

/// A hint listing valid names, with a "did you mean" first when one is close.
pub fn hint<S: AsRef<str>>(name: &str, what: &str, candidates: &[S]) -> Option<String> {
    let mut sorted: Vec<&str> = candidates.iter().map(AsRef::as_ref).collect();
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
