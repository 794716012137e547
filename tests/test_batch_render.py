"""The batch renderer: what one renderer does may not change another's images."""

from __future__ import annotations

import gc

import mujoco
import numpy as np

from torchrl_nav.sim.batch_render import BatchRenderer

SCENE = """
<mujoco>
  <worldbody>
    <light pos="0 0 3"/>
    <geom type="plane" size="2 2 0.1" rgba="0.3 0.5 0.3 1"/>
    <body pos="0 0 0.3"><freejoint/><geom type="box" size="0.2 0.2 0.2" rgba="0.9 0.2 0.1 1"/></body>
  </worldbody>
</mujoco>
"""
CAMERA = {"lookat": np.zeros(3), "distance": 2.0, "azimuth": 30.0, "elevation": -40.0}


def images(renderer: BatchRenderer, model: mujoco.MjModel) -> np.ndarray:
    qpos = np.tile(model.qpos0, (2, 1))
    qpos[1, 0] = 0.5  # the second image sees the box moved
    return renderer.render(qpos, CAMERA)


def test_a_dropped_renderer_leaves_the_others_images_intact():
    model = mujoco.MjModel.from_xml_string(SCENE)
    kept, dropped = BatchRenderer(model, 32, 32), BatchRenderer(model, 32, 32)
    before = images(kept, model)
    assert before[0].std() > 0 and (before[0] != before[1]).any()  # the box is seen, and where it is matters
    images(dropped, model)
    images(kept, model)  # the kept renderer's context is current when the other is collected
    del dropped
    gc.collect()
    np.testing.assert_array_equal(images(kept, model), before)
    kept.close()
