"""Shared check that bad input is refused with a message naming it."""
import pytest


def refused(call, *fragments):
    """call() must raise ValueError whose message contains every fragment;
    returns the message."""
    with pytest.raises(ValueError) as info:
        call()
    message = str(info.value)
    print("refused:", message)
    for f in fragments:
        assert f in message, f"{f!r} missing from message {message!r}"
    return message
