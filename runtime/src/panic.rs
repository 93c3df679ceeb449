//! A caught panic as a message, for the boundaries that turn panics into errors (the C
//! ABI's guard, the USD reader's sandbox, the CLI's one-line report), and [`quietly`],
//! which catches a panic without printing it.
//!
//! The panic hook is process-wide. Swapping it around a call (take, set, restore) races
//! with other threads doing the same: two overlapping calls can leave the silent hook
//! installed for good, or drop a hook the host installed meanwhile. Instead one wrapper
//! hook is installed once, in front of whatever hook was there, and it stays silent only
//! for panics on threads that are inside [`quietly`] (docs/architecture.md § Hardening).

use std::any::Any;
use std::cell::Cell;
use std::panic::{self, AssertUnwindSafe};
use std::sync::Once;

thread_local! {
    /// How many [`quietly`] calls this thread is inside.
    static QUIET: Cell<u32> = const { Cell::new(0) };
}

static WRAPPER: Once = Once::new();

/// Installs the forwarding hook once: panics on a thread inside [`quietly`] are not
/// reported; every other panic goes to the hook that was installed before.
fn install_wrapper() {
    WRAPPER.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            // During thread teardown the flag may be gone: report then.
            if QUIET.try_with(|q| q.get()).unwrap_or(0) == 0 {
                previous(info);
            }
        }));
    });
}

/// Runs `f` on this thread, catching a panic as `Err(payload)` (see [`panic_message`])
/// without the panic hook reporting it. Other threads' panics are reported as usual, and
/// a hook the host installed before the first call keeps receiving them. A hook installed
/// after the first call replaces the wrapper (Rust has one hook); such a host sees the
/// quiet panics too, but nothing else changes.
///
/// The quiet flag is per thread: work that `f` moves to another thread is not quiet
/// unless that thread calls `quietly` itself.
pub fn quietly<T>(f: impl FnOnce() -> T) -> Result<T, Box<dyn Any + Send>> {
    install_wrapper();
    struct Reset;
    impl Drop for Reset {
        fn drop(&mut self) {
            let _ = QUIET.try_with(|q| q.set(q.get().saturating_sub(1)));
        }
    }
    QUIET.with(|q| q.set(q.get() + 1));
    let _reset = Reset;
    panic::catch_unwind(AssertUnwindSafe(f))
}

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

    #[test]
    fn quietly_catches_and_nests() {
        assert_eq!(quietly(|| 5).unwrap(), 5);
        let outer = quietly(|| {
            let inner = quietly(|| panic!("inner"));
            assert_eq!(panic_message(inner.unwrap_err().as_ref()), "inner");
            panic!("outer")
        });
        assert_eq!(panic_message(outer.unwrap_err().as_ref()), "outer");
        assert_eq!(QUIET.with(|q| q.get()), 0, "the flag is reset after a panic");
    }
}
