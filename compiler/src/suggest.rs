//! "Did you mean ...?" suggestions and "valid names are ..." lists for diagnostics.

pub use spinal_runtime::suggest::closest;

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
