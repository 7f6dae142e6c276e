"""Children that a test interrupts with SIGINT."""
import signal


def default_sigint() -> None:
    """`preexec_fn` of such a child: SIGINT at its default disposition, so that Python installs its
    KeyboardInterrupt handler, even when the test run itself was started with SIGINT ignored (a
    background job of a non-interactive shell, `nohup`), which a child would otherwise inherit."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
