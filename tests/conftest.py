"""Suite-wide guards."""

import signal
import warnings

import pytest


@pytest.fixture(autouse=True)
def _sigint_handler_is_left_as_found(request):
    """Restore the SIGINT handler after each test, with a warning naming a test that changed it.

    Libraries that install their own Ctrl-C handling (Ray, Tune, ...) can leave a handler behind; the next
    test of train()'s Ctrl-C behaviour would then test that handler instead (train() leaves an ignored
    SIGINT alone), so the suite undoes it here and says where it came from.
    """
    before = signal.getsignal(signal.SIGINT)
    yield
    after = signal.getsignal(signal.SIGINT)
    if after is not before:
        signal.signal(signal.SIGINT, before if before is not None else signal.default_int_handler)
        warnings.warn(f"{request.node.nodeid} left SIGINT handled by {after!r}; restored", stacklevel=1)
