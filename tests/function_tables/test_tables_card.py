"""The white-furnace card's own check (reference/lobe_integral.furnace_check) passes on the card's frame, and
fails when the table holds another material's lobes (the check can fail)."""

import chiaroscuro as cs
from chiaroscuro.render import recipe_from_techniques
from chiaroscuro.techniques.brdf import lafortune
from chiaroscuro.techniques.brdf import LOBE_TABLE_CARDS as CARDS, lobe_table


def _measure(monkeypatch=None):
    card = CARDS[0]
    scene = cs.demo_scene(card.scene)
    frame = cs.Renderer(160, 120).render(scene, scene.camera, recipe_from_techniques(card.techniques))
    return card.check.measure(frame, scene)


def test_the_furnace_card_meets_its_check():
    measure = _measure()
    print(measure.sentence)
    assert measure.ok


def test_the_check_fails_with_another_materials_table(monkeypatch):
    felt = cs.Lafortune.preset("felt", environment_weights="table")
    monkeypatch.setitem(lafortune.OPTIONAL_PARTS, "table",
                        lambda gpu, brdf: lobe_table.lobe_table(gpu, felt) if brdf.environment_weights == "table" else None)
    measure = _measure()
    print(measure.sentence)
    assert not measure.ok
