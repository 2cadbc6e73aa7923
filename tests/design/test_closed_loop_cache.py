"""The closed loop's Function cache is bounded (least recently used dropped) and keyed by the whole design."""
from ncskit.design import closed_loop
from ncskit.design.closed_loop import CACHE_SIZE, _cached, controller_step


def test_cache_is_bounded_lru(pendulum):
    designs = [pendulum.with_(controller={"k": 1.0 + i}) for i in range(CACHE_SIZE + 5)]
    first = _cached("test-lru", designs[0], object)
    assert _cached("test-lru", designs[0], object) is first  # a hit
    for d in designs[1:]:
        _cached("test-lru", d, object)
        _cached("test-lru", designs[0], object)  # keeps the first one recently used
    assert len(closed_loop._CACHE) <= CACHE_SIZE
    cached = {key[1] for key in closed_loop._CACHE if key[0] == "test-lru"}
    assert designs[0].hash in cached and designs[-1].hash in cached
    assert designs[1].hash not in cached  # the least recently used went first
    assert _cached("test-lru", designs[0], object) is first

def test_key_covers_every_setting(pendulum):
    other = pendulum.with_(adaptation={"gamma": 1e3})
    assert controller_step(pendulum) is controller_step(pendulum)
    assert controller_step(other) is not controller_step(pendulum)
