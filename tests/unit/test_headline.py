"""The report's headline says why a number is missing instead of printing a meaningless
one."""
import math

from intrudem.report.headline import drag_rows, events_sentence, top_layer

DRAG = {"mean_force": 10.0, "force_std": 2.0, "initial_peak_force": 30.0,
        "initial_peak_height": 0.005, "events": 3, "fraction": 0.2, "floor": 0.5,
        "event_spacing": 0.004, "event_spacing_std": 0.001, "event_spacing_d": 1.33,
        "event_frequency": 0.3, "mean_drop": 4.0, "drop_std": 1.0, "max_drop": 6.0,
        "top_layer_depth": 0.012}


def row(rows, quantity):
    return next(r for r in rows if r[0] == quantity)


def test_a_top_layer_above_the_surface_is_not_printed():
    assert top_layer(DRAG) == (0.012, "depth below the free surface")
    depth, note = top_layer({**DRAG, "top_layer_depth": -0.002})
    assert math.isnan(depth) and note == ("not measured: the last event lies 2 mm above "
                                          "the free surface")
    depth, note = top_layer({**DRAG, "top_layer_depth": None})
    assert math.isnan(depth) and note.startswith("not measured")
    r = row(drag_rows({**DRAG, "top_layer_depth": -0.002}), "top layer without events")
    assert math.isnan(r[1]) and r[4].startswith("not measured")


def test_the_events_sentence_fits_the_count():
    assert events_sentence(DRAG) == ("It shows 3 loading/rupture events, 4 +- 1 mm apart "
                                     "(1.33 d), each dropping the force by 4 N/m on "
                                     "average; none in the top 12 mm.")
    one = events_sentence({**DRAG, "events": 1, "event_spacing": math.nan})
    assert one.startswith("It shows 1 loading/rupture event, each dropping") and \
        "apart" not in one
    assert events_sentence({**DRAG, "events": 0}) == "It shows no loading/rupture event."
    r = row(drag_rows({**DRAG, "events": 1}), "event spacing")
    assert r[4] == "not measured: 1 event(s), a spacing needs two"
