"""Per-body net contact forces, computed on the device from MuJoCo Warp's contact list.

legged_gym reads `net_contact_forces` (num_envs, num_bodies, 3) for foot contacts, stumbles and
collision penalties. MuJoCo Warp only fills `cfrc_ext` when a sensor asks for it (and then does a
full post-constraint RNE), so this kernel decodes each active contact's force straight from the
solver (`efc_force`) and adds it, in the world frame, to the two bodies it touches.
"""

import warp as wp
from mujoco_warp._src.support import contact_force_fn


@wp.kernel
def _accumulate_body_contact_forces(
    opt_cone: int,
    njmax: int,
    geom_bodyid: wp.array[int],
    nacon: wp.array[int],
    contact_frame: wp.array[wp.mat33],
    contact_friction: wp.array[wp.types.vector(5, float)],
    contact_dim: wp.array[int],
    contact_efc_address: wp.array2d[int],
    contact_worldid: wp.array[int],
    contact_adhesion: wp.array[float],
    contact_geom: wp.array[wp.vec2i],
    efc_force: wp.array2d[float],
    body_force_out: wp.array2d[wp.vec3],
):
    cid = wp.tid()
    if cid >= nacon[0]:
        return
    if contact_efc_address[cid, 0] < 0:
        return
    worldid = contact_worldid[cid]
    wrench = contact_force_fn(
        opt_cone,
        contact_frame,
        contact_friction,
        contact_dim,
        contact_efc_address,
        contact_adhesion,
        efc_force,
        njmax,
        nacon,
        worldid,
        cid,
        True,
    )
    # The contact normal points from geom[0] to geom[1]: the force pushes geom[1] along it.
    force = wp.spatial_top(wrench)
    geoms = contact_geom[cid]
    wp.atomic_add(body_force_out, worldid, geom_bodyid[geoms[1]], force)
    wp.atomic_sub(body_force_out, worldid, geom_bodyid[geoms[0]], force)


def body_contact_forces(m, d, out: wp.array2d):
    """Fill `out` (nworld, nbody) vec3 with each body's net contact force in the world frame."""
    out.zero_()
    wp.launch(
        _accumulate_body_contact_forces,
        dim=d.naconmax,
        inputs=[
            m.opt.cone,
            d.njmax,
            m.geom_bodyid,
            d.nacon,
            d.contact.frame,
            d.contact.friction,
            d.contact.dim,
            d.contact.efc_address,
            d.contact.worldid,
            d.contact.adhesion,
            d.contact.geom,
            d.efc.force,
        ],
        outputs=[out],
    )
