"""The stop-signal stretches of harness.stops, in this process (the commands' tests send real
signals to real processes: tests/harness/test_runner.py, tests/test_bad_input.py)."""
import signal

import pytest

from harness import stops


@pytest.fixture
def sigint_restored():
    before = signal.getsignal(signal.SIGINT)
    yield
    signal.signal(signal.SIGINT, before)


def test_ctrl_c_once_raises_the_first_and_drops_the_rest(sigint_restored):
    stops.ctrl_c_once()
    with pytest.raises(KeyboardInterrupt):
        signal.raise_signal(signal.SIGINT)
    signal.raise_signal(signal.SIGINT)            # dropped: no exception
    # also after a stretch that swapped the handlers and put this one back
    with stops.ignored():
        signal.raise_signal(signal.SIGINT)
    with stops.held():
        signal.raise_signal(signal.SIGINT)        # held, raised again at the end: dropped
    signal.raise_signal(signal.SIGINT)


def test_held_raises_a_first_ctrl_c_at_the_end_of_its_stretch(sigint_restored):
    stops.ctrl_c_once()
    done = []
    with pytest.raises(KeyboardInterrupt):
        with stops.held():
            signal.raise_signal(signal.SIGINT)
            done.append("the stretch finished")
    assert done == ["the stretch finished"]
