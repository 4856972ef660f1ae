"""Where each network sits: its name, its inputs, its features, its slice of theta.

The layout half of compiling a controller specification
(:class:`~adaptive_nn_control.law.build.NeuralSMCLaw`):
:func:`network_layout` names every network, resolves its inputs, groups
the networks that share features, places each in theta and builds the
kernel's :class:`~adaptive_nn_control.law.kernel.FeatureMap`;
:func:`state_layout` gives the slices and labels of the controller state
``xc = [eta (n), theta (all weights), psi (n (n+1))]``; the projection
boxes keep the weights of partition-of-unity networks on G inside the
bounds on G.
"""

import numpy as np

from ..bases.base import kernel_factors
from . import kernel
from .networks import Network

__all__ = ["network_layout", "state_layout"]


_KINDS = {"gaussian": kernel.GAUSSIAN, "normalized_gaussian": kernel.NORMALIZED_GAUSSIAN,
          "hat": kernel.HAT}


def _as_list(item):
    if item is None:
        return []
    if isinstance(item, Network):
        return [item]
    if isinstance(item, (list, tuple)):
        for net in item:
            if not isinstance(net, Network):
                raise TypeError(
                    f"expected Network instances; received {type(net).__name__}")
        return list(item)
    raise TypeError(f"expected None, a Network or a list of Networks; received "
                    f"{type(item).__name__}")


def _ints(values):
    return np.asarray(values, dtype=np.int64).reshape(-1)


def _floats(values):
    return np.ascontiguousarray(values, dtype=np.float64).reshape(-1)


# -- step 2: networks ------------------------------------------------------------------

def _named_entries(n, f_nets, G_nets):
    """Every network as ``(net, row j, channel m, function label, name)``, names unique."""
    if f_nets is None:
        f_nets = [None] * n
    if G_nets is None:
        G_nets = [[None] * n for _ in range(n)]
    if not isinstance(f_nets, (list, tuple)) or len(f_nets) != n:
        raise ValueError(f"f_nets: expected a list of {n} entries (one per row of f); "
                         f"received {type(f_nets).__name__} of length "
                         f"{len(f_nets) if hasattr(f_nets, '__len__') else '?'}")
    if (not isinstance(G_nets, (list, tuple)) or len(G_nets) != n
            or any(not isinstance(r, (list, tuple)) or len(r) != n for r in G_nets)):
        raise ValueError(f"G_nets: expected a nested list of shape ({n}, {n}) "
                         "(entry [j][k] for g_jk)")
    entries = []
    for j in range(n):
        try:
            entries += [(net, j, 0, f"f{j}") for net in _as_list(f_nets[j])]
        except TypeError as exc:
            raise TypeError(f"f_nets[{j}]: {exc}") from None
        for k in range(n):
            try:
                entries += [(net, j, k + 1, f"g{j}{k}") for net in _as_list(G_nets[j][k])]
            except TypeError as exc:
                raise TypeError(f"G_nets[{j}][{k}]: {exc}") from None
    # names: the user's, else the function label (suffixed when several)
    counts = {}
    for _, _, _, lab in entries:
        counts[lab] = counts.get(lab, 0) + 1
    seen, named = {}, []
    for net, j, m, lab in entries:
        if net.name is not None:
            name = net.name
        else:
            seen[lab] = seen.get(lab, 0) + 1
            name = lab if counts[lab] == 1 else f"{lab}_{seen[lab] - 1}"
        named.append((net, j, m, lab, name))
    names = [e[4] for e in named]
    dup = sorted({nm for nm in names if names.count(nm) > 1})
    if dup:
        raise ValueError(f"networks: names must be unique; repeated: {dup}")
    return named


def _resolve_inputs(net, name, state_labels):
    """The plant-state indices a network reads."""
    n = len(state_labels)
    label_index = {lab: i for i, lab in enumerate(state_labels)}
    idx = []
    for i in net.inputs:
        if isinstance(i, str):
            if i not in label_index:
                raise ValueError(f"network {name!r}: input {i!r} is not a plant state; "
                                 f"states are {list(state_labels)}")
            idx.append(label_index[i])
        else:
            if not 0 <= i < n:
                raise ValueError(f"network {name!r}: input index {i} out of range 0..{n - 1}")
            idx.append(int(i))
    return tuple(idx)


def _feature_map(groups):
    """The kernel's :class:`~adaptive_nn_control.law.kernel.FeatureMap` of the groups.

    Returns ``(feature_map, external)``: ``external`` lists ``(basis,
    inputs)`` of the groups whose features Python computes, in the order
    of ``xi_external``.
    """
    g_start, g_size, g_factors, g_external = [], [], [0], []
    f_kind, f_size, f_bias, f_inputs, f_params = [], [], [], [0], []
    i_state, i_lower, i_upper, centre, inv_width = [], [], [], [], []
    external, ext_off, off = [], 0, 0
    for grp in groups:
        basis, inputs = grp["basis"], grp["inputs"]
        g_start.append(off)
        g_size.append(basis.n_features)
        factors = kernel_factors(basis)
        if factors is None:
            g_external.append(ext_off)
            external.append((basis, np.asarray(inputs, dtype=int)))
            ext_off += basis.n_features
        else:
            g_external.append(-1)
            d0 = 0
            for fac in factors:
                C = np.asarray(fac["centre"], float)
                d = C.shape[1]
                f_kind.append(_KINDS[fac["kind"]])
                f_size.append(C.shape[0] + int(fac["bias"]))
                f_bias.append(int(fac["bias"]))
                f_params.append(len(centre))
                centre.extend(C.ravel())
                inv_width.extend(np.asarray(fac["inv_width"], float).ravel())
                i_state.extend(inputs[d0:d0 + d])
                i_lower.extend(fac["lower"])
                i_upper.extend(fac["upper"])
                f_inputs.append(len(i_state))
                d0 += d
        g_factors.append(len(f_kind))
        grp["xi"] = slice(off, off + basis.n_features)
        off += basis.n_features
    fmap = kernel.FeatureMap(
        group_start=_ints(g_start), group_size=_ints(g_size), group_factors=_ints(g_factors),
        group_external=_ints(g_external), factor_kind=_ints(f_kind), factor_size=_ints(f_size),
        factor_bias=_ints(f_bias), factor_inputs=_ints(f_inputs), input_state=_ints(i_state),
        input_lower=_floats(i_lower), input_upper=_floats(i_upper),
        factor_params=_ints(f_params), centre=_floats(centre), inv_width=_floats(inv_width),
        n_features=int(off))
    return fmap, external


def network_layout(n, state_labels, f_nets, G_nets):
    """Networks named and placed: ``(networks, groups, feature_map, external)``.

    ``networks``: one dict per network, in state order (``name``,
    ``network``, ``row``, ``channel``, ``function``, ``inputs``, ``theta``
    (its slice of theta), ``rate``, ``group``). Networks that share a basis
    object and inputs form a group whose features are computed once; each
    group's weights are one block of theta.
    """
    groups = {}
    for net, j, m, lab, name in _named_entries(n, f_nets, G_nets):
        key = (id(net.basis), _resolve_inputs(net, name, state_labels))
        groups.setdefault(key, []).append((net, j, m, lab, name))
    group_list = [dict(basis=members[0][0].basis, inputs=inputs, members=members)
                  for (_, inputs), members in groups.items()]
    fmap, external = _feature_map(group_list)
    networks, toff = [], 0
    for gi, grp in enumerate(group_list):
        k = grp["basis"].n_features
        for net, j, m, lab, name in grp["members"]:
            networks.append(dict(name=name, network=net, row=j, channel=m, function=lab,
                                 inputs=grp["inputs"], theta=slice(toff, toff + k),
                                 rate=net.rate, group=gi))
            toff += k
    return networks, group_list, fmap, external


def _projection_boxes(networks, groups, G_lower, G_upper, enabled):
    """Per-weight box ``[lo, hi]`` that keeps each g_hat_jk in its bounds, or None.

    Only for partition-of-unity networks on G: their output is a convex
    combination of the weights, so a box on the weights bounds the output.
    The box of an entry made of r networks is ``[lower / r, upper / r]``.
    """
    n_theta = sum(d["theta"].stop - d["theta"].start for d in networks)
    lo, hi = np.full(n_theta, -np.inf), np.full(n_theta, np.inf)
    per_entry = {}
    for d in networks:
        per_entry[(d["row"], d["channel"])] = per_entry.get((d["row"], d["channel"]), 0) + 1
    any_box = False
    for d in networks:
        j, m = d["row"], d["channel"]
        if enabled and m > 0 and groups[d["group"]]["basis"].partition_of_unity:
            r = per_entry[(j, m)]
            lo[d["theta"]] = G_lower[j, m - 1] / r
            hi[d["theta"]] = G_upper[j, m - 1] / r
            any_box = True
    return (lo, hi) if any_box else None


# -- step 3: the controller state ----------------------------------------------------

def state_layout(n, networks):
    """``(sl_eta, sl_theta, sl_psi, labels)`` of ``xc = [eta, theta, psi]``."""
    n_theta = sum(d["theta"].stop - d["theta"].start for d in networks)
    nstates = n + n_theta + n * (n + 1)
    labels = [f"eta[{j}]" for j in range(n)]
    for d in networks:
        labels += [f"theta_{d['name']}[{i}]" for i in range(d["theta"].stop - d["theta"].start)]
    labels += [f"psi[{j},{m}]" for j in range(n) for m in range(n + 1)]
    return slice(0, n), slice(n, n + n_theta), slice(n + n_theta, nstates), labels
