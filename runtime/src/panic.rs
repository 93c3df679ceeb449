//! A caught panic as a message, for the boundaries that turn panics into errors (the C
//! ABI's guard, the USD reader's sandbox, the CLI's one-line report).

use std::any::Any;

/// The text a panic was raised with (`panic!("...")` gives a `&str` or a `String`), or
/// "panic without a message".
pub fn panic_message(payload: &(dyn Any + Send)) -> String {
    payload.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| payload.downcast_ref::<String>().cloned()).unwrap_or_else(|| "panic without a message".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_payload_kinds_and_others_give_a_message() {
        let text = std::panic::catch_unwind(|| panic!("static")).unwrap_err();
        assert_eq!(panic_message(text.as_ref()), "static");
        let formatted = std::panic::catch_unwind(|| panic!("formatted {}", 7)).unwrap_err();
        assert_eq!(panic_message(formatted.as_ref()), "formatted 7");
        let other = std::panic::catch_unwind(|| std::panic::panic_any(3u8)).unwrap_err();
        assert_eq!(panic_message(other.as_ref()), "panic without a message");
    }
}
