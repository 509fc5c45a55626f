"""The simulated empirical BSSRDF (note VIII): its walk against closed forms, its tables, the tabulated model."""

from __future__ import annotations

import numpy as np
import pytest

from scatterlab.bssrdf import Medium, tables
from scatterlab.bssrdf.empirical import walk
from scatterlab.bssrdf.fresnel import fresnel_transmittance
from scatterlab.bssrdf.models import MODELS
from scatterlab.bssrdf.reference import simulate
from scatterlab.bssrdf.reflectance import total_diffuse_reflectance
from scatterlab.bssrdf.tabulated import needed_nodes, tabulated_parameters
from scatterlab.errors import ScatterLabError

Z = np.array([0.0, 0.0, 1.0])
EDGES = np.concatenate([[0.0], np.geomspace(0.05, 60.0, 24)])  # mean free paths


def plane_albedo(albedo: float, mu0: float) -> float:
    """Isotropic scattering, index-matched half space: r(μ₀) = 1 − H(μ₀)√(1 − ϖ) (Chandrasekhar 1960, §69),
    H from 1/H(μ) = √(1 − ϖ) + (ϖ/2) ∫₀¹ μ′H(μ′)/(μ + μ′) dμ′ by fixed-point iteration on Gauss–Legendre nodes."""
    x, w = np.polynomial.legendre.leggauss(200)
    mu, w = 0.5 * (x + 1), 0.5 * w
    h = np.ones_like(mu)
    root = np.sqrt(1 - albedo)
    for _ in range(2000):
        h = 1 / (root + albedo / 2 * (w * mu * h / (mu[:, None] + mu)).sum(axis=1))
    h0 = 1 / (root + albedo / 2 * np.sum(w * mu * h / (mu0 + mu)))
    return 1 - h0 * root


def single_scattering(albedo: float, eta: float) -> float:
    """Normal incidence, isotropic phase: α/2 ∫₀¹ T₂₁(μ) μ/(1 + μ) dμ (depth e^{−z}, escape e^{−z/μ})."""
    x, w = np.polynomial.legendre.leggauss(200)
    mu, w = 0.5 * (x + 1), 0.5 * w
    return albedo / 2 * np.sum(w * fresnel_transmittance(mu, 1 / eta) * mu / (1 + mu))


@pytest.mark.parametrize("albedo, incidence", [(0.5, 0.0), (0.9, 0.0), (0.9, 60.0)])
def test_walk_reflects_chandrasekhars_plane_albedo(albedo, incidence):
    expected = plane_albedo(albedo, np.cos(np.radians(incidence)))
    for connections in (True, False):
        result = walk(albedo, 0.0, 1.0, incidence, EDGES, walks=40_000, batches=8, seed=1, connections=connections)
        for tally in (result.escaped, result.total.sum(axis=(1, 2, 3))):  # every exit; the binned disc (≤ 60 mfp)
            mean, error = result.mean_and_error(tally)
            assert abs(mean - expected) < 4 * error + 2e-3 * expected, (connections, mean, error, expected)


def test_single_scattering_matches_its_closed_form():
    for albedo, eta in ((0.3, 1.3), (0.8, 1.5)):
        expected = single_scattering(albedo, eta)
        for connections in (True, False):
            result = walk(albedo, 0.0, eta, 0.0, EDGES, walks=40_000, batches=8, seed=2, connections=connections)
            mean, error = result.mean_and_error(result.single.sum(axis=(1, 2, 3)))
            assert abs(mean - expected) < 4 * error, (albedo, eta, connections, mean, error, expected)


def test_connections_agree_with_exits_and_cut_the_variance():
    """Both estimators of note VIII measure one profile (anisotropic, oblique); the connections' variance per
    annulus is several times lower at equal walks (measured 4–25×; asserted ≥ 2× in the median)."""
    kwargs = dict(walks=40_000, batches=8, seed=3)
    edges = np.linspace(0.0, 8.0, 17)
    a = walk(0.95, 0.5, 1.4, 45.0, edges, connections=True, **kwargs)
    b = walk(0.95, 0.5, 1.4, 45.0, edges, connections=False, **kwargs)
    (ma, ea), (mb, eb) = (r.mean_and_error(r.total.sum(axis=3)) for r in (a, b))  # (r, φ)
    z = (ma - mb) / np.sqrt(ea**2 + eb**2)
    assert np.abs(z).max() < 4.5 and np.mean(z**2) < 2.0, (np.abs(z).max(), np.mean(z**2))
    (_, va), (_, vb) = (r.mean_and_error(r.total.sum(axis=(2, 3))) for r in (a, b))
    assert np.median(vb**2 / va**2) > 2.0


def test_walk_matches_the_independent_reference():
    """The note's walk and the project's older reference (its own code: direction-sampled connections)."""
    m = Medium(0.95, 0.05, 0.3, 1.3)
    edges = np.linspace(0.0, 6.0, 13)
    ref = simulate(m, walks=64_000, radius_edges_m=edges, azimuth_bins=2, batches=16, seed=4)
    ours = walk(0.95, 0.3, 1.3, 0.0, edges, azimuth_bins=1, walks=64_000, batches=16, seed=5)
    mean, error = ours.mean_and_error(ours.total.sum(axis=(2, 3)))
    ref_per = ref.single.sum(axis=(2, 3)) + ref.multiple.sum(axis=(2, 3))
    ref_mean, ref_error = ref_per.mean(axis=0), ref_per.std(axis=0, ddof=1) / 4
    z = (mean - ref_mean) / np.sqrt(error**2 + ref_error**2)
    assert np.abs(z).max() < 4.5, z


def test_walk_refuses_bad_input():
    for kwargs in (dict(albedo=1.5), dict(g=1.0), dict(eta=0.5), dict(incidence_deg=95.0)):
        args = dict(albedo=0.5, g=0.0, eta=1.3, incidence_deg=0.0) | kwargs
        with pytest.raises(ScatterLabError):
            walk(radius_edges=EDGES, walks=100, **args)
    with pytest.raises(ScatterLabError, match="radius edges"):
        walk(0.5, 0.0, 1.3, 0.0, [0.5, 1.0])


# ---------------------------------------------------------------- tables

def test_nodes_are_cached_with_their_provenance_and_shared_as_one_file(tmp_path, monkeypatch):
    settings = tables.Settings(walks=500, batches=4, seed=7, folder=tmp_path / "cache", progress=False)
    key = (15, 0, 3, 0)
    node = tables.Table(settings).node(key)
    assert tables.Table(settings).path(key).exists()
    assert node.provenance["walks"] == 500 and node.provenance["seed"] == 7 and node.provenance["version"] == 1
    assert node.provenance["alpha_prime"] == pytest.approx(0.01) and node.provenance["eta"] == 1.3

    def no_walk(*args, **kwargs):
        raise AssertionError("a cached node was walked again")

    monkeypatch.setattr(tables, "walk", no_walk)
    again = tables.Table(settings).node(key)
    np.testing.assert_array_equal(again.total, node.total)
    shared = tables.write_table(tmp_path / "shared.npz", [node])
    with pytest.raises(ScatterLabError, match="already exists"):
        tables.write_table(shared, [node])
    other = tables.Settings(walks=500, seed=7, folder=tmp_path / "elsewhere", progress=False)
    imported = tables.import_table(shared, tables.Table(other))
    assert [n.key for n in imported] == [key] and tables.Table(other).path(key).exists()
    (tmp_path / "junk.npz").write_bytes(b"not a table")
    with pytest.raises(ScatterLabError, match="not a BSSRDF table"):
        tables.import_table(tmp_path / "junk.npz")
    tables.Table(settings).path(key).write_bytes(b"damaged")
    monkeypatch.undo()
    rebuilt = tables.Table(settings).node(key)  # a damaged cache entry is walked again
    np.testing.assert_array_equal(rebuilt.total, node.total)  # same seed, same node


def test_grid_bins_are_consistent():
    edges = tables.GRID.radius_edges
    assert edges[0] == 0 and edges[1] == tables.GRID.r_min and np.all(np.diff(edges) > 0)
    assert edges[-1] == pytest.approx(tables.GRID.r_max, rel=0.01)
    centres = 0.5 * (edges[1:-1] + edges[2:])
    assert np.allclose(tables.GRID.radius_index(edges[1:]), np.arange(len(edges) - 1) + 0.5)
    assert np.all(np.diff(tables.GRID.radius_index(centres)) > 0)
    assert tables.bracket((0.0, 1.0, 2.0), 1.0, "x") == [(1, 1.0)]
    with pytest.raises(ScatterLabError, match="covers g"):
        tables.bracket(tables.GRID.g_nodes, 0.99, "g")


# ---------------------------------------------------------------- the model

def _node_medium(t_index: int, eta: float, g: float = 0.0) -> Medium:
    """A medium exactly on a table node (σt′ = 1000 m⁻¹)."""
    alpha_p = float(tables.GRID.alpha_prime_nodes[t_index])
    albedo = alpha_p / (1 - g + g * alpha_p)
    sigma_t = 1000.0 / (1 - g * albedo)
    return Medium(albedo * sigma_t, (1 - albedo) * sigma_t, g, eta)


def test_tabulated_integrates_to_the_walks_reflectance_and_to_chandrasekhar():
    """π∫S_d dA of the model, times 4C_φ(1/η), is the node's total escape; at η = 1 that is r(1) of
    Chandrasekhar (the table's 64 mean free paths hold all but a sliver of it at these albedos)."""
    from scatterlab.bssrdf.fresnel import c_phi
    from scatterlab.bssrdf.tabulated import table

    for t_index, eta in ((9, 1.0), (6, 1.3)):
        m = _node_medium(t_index, eta)
        node = table().node((t_index, 0, tables.GRID.eta_nodes.index(eta), 0))
        integral = 4 * c_phi(1 / eta) * total_diffuse_reflectance("tabulated", m)
        # the binned tallies and the escapes are two estimates from one walk (each with about escaped_error);
        # the model's interpolation between bin centres adds < 1 % (measured 0.5–0.8 %)
        assert abs(integral - node.escaped) < 8 * node.escaped_error + 0.01 * node.escaped, (integral, node.escaped)
        if eta == 1.0:
            expected = plane_albedo(float(m.albedo), 1.0)
            assert abs(node.escaped - expected) < 4 * node.escaped_error, (node.escaped, expected)


def test_tabulated_agrees_with_an_independent_walk_between_nodes():
    """skin1, green (α′ = 0.84, between nodes): per annulus 0.5–8 mfp against the reference walk, within the
    table's and the reference's noise (z < 4) plus the interpolation error measured with long walks (3 %)."""
    from scatterlab.bssrdf.profiles import annulus_profiles
    from scatterlab.bssrdf.tabulated import table
    from scatterlab.materials.measured import material

    m = material("skin1").medium().channel(1)
    mfp = 1 / float(m.reduced_sigma_t)
    edges = np.arange(0.5, 8.01, 0.5) * mfp
    ref = simulate(m, walks=64_000, radius_edges_m=np.concatenate([[0.0], edges]), batches=16, seed=11)
    mean, error = (v[1:] for v in ref.exitance("total", azimuth_average=True))
    model = annulus_profiles(m, ["tabulated", "directional"], 0.0, edges)
    nodes = [table().node(k) for k in needed_nodes(m, 0.0)]  # the nodes the model read, for their noise
    table_noise = max(float(np.median(n.error.sum(axis=(1, 2)) / np.maximum(n.total.sum(axis=(1, 2)), 1e-30)))
                      for n in nodes)
    ratio = model["tabulated"] / mean
    allowed = 4 * np.hypot(error / mean, 3 * table_noise) + 0.03
    assert np.all(np.abs(ratio - 1) < allowed), (ratio, allowed)
    assert np.abs(model["directional"] / mean - 1).max() > 0.5  # the dipole is far off here (the 2.3×)


def test_tabulated_shifts_light_forward_at_oblique_incidence_and_is_symmetric_at_normal():
    m = _node_medium(8, 1.3)
    x = np.array([[1e-3, 0, 0], [-1e-3, 0, 0], [0, 1e-3, 0], [0, -1e-3, 0]])
    wi60 = np.array([-np.sin(np.radians(60)), 0, np.cos(np.radians(60))])
    forward, backward, side1, side2 = MODELS["tabulated"](m, np.zeros(3), Z, wi60, x, np.broadcast_to(Z, x.shape))
    assert forward > 1.2 * backward and side1 == pytest.approx(side2)
    normal = MODELS["tabulated"](m, np.zeros(3), Z, Z, x, np.broadcast_to(Z, x.shape))
    assert np.allclose(normal, normal[0], rtol=1e-9)
    far = MODELS["tabulated"](m, np.zeros(3), Z, Z, np.array([[0.07, 0, 0]]), Z[None])  # 70 mfp: past the table
    assert far[0] == 0.0


def test_tabulated_refuses_media_outside_its_table():
    with pytest.raises(ScatterLabError, match="reduced albedos up to"):
        tabulated_parameters(Medium(1000.0, 0.0, 0.0, 1.3))
    with pytest.raises(ScatterLabError, match="covers g"):
        tabulated_parameters(Medium(1000.0, 10.0, 0.97, 1.3))
    with pytest.raises(ScatterLabError, match="covers η"):
        tabulated_parameters(Medium(1000.0, 10.0, 0.0, 2.5))
    from scatterlab.bssrdf.inversion import reflectance_table

    with pytest.raises(ScatterLabError, match="closed-form model"):
        reflectance_table("tabulated", 1.3)


def test_tabulated_kernel_evaluates_the_numpy_model():
    import sys

    sys.path.insert(0, __import__("os").path.dirname(__file__))
    from test_bssrdf_models import kernel_and_numpy, random_exits

    m = Medium(np.array([900.0, 800.0, 700.0]), np.array([60.0, 150.0, 300.0]), 0.0, 1.3)
    xo, wi = random_exits(np.random.default_rng(0), 400, 2e-3, 85)
    got, expected = kernel_and_numpy("tabulated", m, xo, wi)
    assert np.allclose(got, expected, rtol=1e-4, atol=1e-6 * expected.max())


XML = """<scene version="3.0.0">
    <integrator type="sss_reference"/>
    <sensor type="orthographic">
        <transform name="to_world"><scale value="0.00001, 0.00001, 1"/>
            <lookat origin="0, -1, 0.02" target="0, 0, 0.02" up="0, 0, 1"/></transform>
        <film type="hdrfilm"><integer name="width" value="2"/><integer name="height" value="2"/>
            <rfilter type="box"/></film>
    </sensor>
    <shape type="sphere">
        <float name="radius" value="0.02"/><point name="center" value="0, 0, 0.02"/>
        <bsdf type="bssrdf">
            <string name="model" value="{model}"/>
            <rgb name="sigma_s" value="740, 880, 1010"/><rgb name="sigma_a" value="32, 170, 480"/>
            <float name="eta" value="1.3"/>
        </bsdf>
    </shape>
    <emitter type="directional"><vector name="direction" value="{direction}"/><rgb name="irradiance" value="1"/></emitter>
</scene>"""


def assert_the_xml_pixel_is_the_quadrature(model: str, allowance: float) -> None:
    """skin1 in the XML scene with ``model`` (``import scatterlab.mitsuba``): the front pixel's mean over 24
    passes equals the quadrature of the same integral with the numpy model, within 4.5 standard errors plus
    ``allowance`` (relative)."""
    import sys

    sys.path.insert(0, __import__("os").path.dirname(__file__))
    from test_sss_reference import LIGHT, _mi, _quadrature, pass_images

    mi = _mi()  # a variant first, as a user would set one
    import scatterlab.mitsuba  # noqa: F401 - registers the plugins

    scene = mi.load_string(XML.format(model=model, direction=", ".join(f"{v:.6f}" for v in LIGHT)))
    medium = Medium(np.array([740.0, 880.0, 1010.0]), np.array([32.0, 170.0, 480.0]), 0.0, 1.3)
    expected = _quadrature(medium, model)
    samples = pass_images(scene, passes=24, spp=256).mean(axis=(1, 2))
    mean, error = samples.mean(axis=0), samples.std(axis=0, ddof=1) / np.sqrt(len(samples))
    assert np.all(expected > 0)
    assert np.all(np.abs(mean - expected) < 4.5 * error + allowance * expected), (mean, error, expected)


def test_an_xml_scene_renders_the_tabulated_model_through_sss_reference():
    """The renderer evaluates the table as numpy does (the allowance: float32 against float64)."""
    assert_the_xml_pixel_is_the_quadrature("tabulated", 2e-3)


def test_cli_tabulate_and_profile(cli, tmp_path):
    code, _, err = cli("bssrdf", "tabulate", "--material", "skin1", "--incidence", "0", "--walks", "500",
                       "--out", str(tmp_path / "skin1.npz"))
    assert code == 0 and (tmp_path / "skin1.npz").exists() and "nodes ready" in err
    code, _, err = cli("bssrdf", "tabulate", "--material", "skin1", "--incidence", "0", "--walks", "500",
                       "--out", str(tmp_path / "skin1.npz"))
    assert code != 0 and "already exists" in err
    for bad in (["--albedo", "1.2"], ["--material", "unobtainium"], ["--albedo", "0.5", "--g", "0.99"]):
        code, _, err = cli("bssrdf", "tabulate", *bad)
        assert code != 0 and "Traceback" not in err
    code, out, _ = cli("bssrdf", "profile", "--material", "skin1", "--models", "tabulated,directional", "--reference",
                       "--walks", "20000", "--json")
    import json

    doc = json.loads(out)
    annuli = doc["annuli"]
    assert set(annuli["models"]) == {"tabulated", "directional"} and len(annuli["reference"]) == 16
    assert len(doc["models"]["tabulated"]) == len(doc["x_m"])


def test_the_field_path_reads_the_same_table_as_the_channel_path():
    """Textured and spectral media interpolate in t and g per lane; on constant channels that is the channel
    path's interpolation, done later."""
    from scatterlab.bssrdf.tabulated import tabulated_lane_parameters

    m = Medium(np.array([900.0, 800.0, 700.0]), np.array([60.0, 150.0, 300.0]), np.array([0.0, 0.1, 0.2]), 1.3)
    x = np.array([[1e-3, 0, 0], [-2e-3, 1e-3, 0], [0, 4e-3, 0]])
    wi = np.array([-np.sin(0.7), 0, np.cos(0.7)])
    channels = MODELS["tabulated"](m, np.zeros(3), Z, wi, x, np.broadcast_to(Z, x.shape))
    lanes = MODELS["tabulated"](m, np.zeros(3), Z, wi, x, np.broadcast_to(Z, x.shape),
                                params=tabulated_lane_parameters(m))
    assert np.allclose(lanes, channels, rtol=1e-9)
    assert channels.shape == (3, 3) and np.all(channels >= 0)
    for c in range(3):  # each channel alone, as a scalar medium
        alone = MODELS["tabulated"](m.channel(c), np.zeros(3), Z, wi, x, np.broadcast_to(Z, x.shape))
        assert np.allclose(alone, channels[:, c], rtol=1e-12)


@pytest.mark.parametrize("incidence", [30.0, 45.0, 70.0])
def test_tabulated_agrees_with_the_reference_at_oblique_incidence(incidence):
    """skin1 green, per (radius, azimuth) cell of the reference (`bssrdf profile --reference`'s walk) from 0.5
    to 6 mfp: within the noise of both (z < 4) plus the 3 % interpolation allowance; the light goes forward."""
    from scatterlab.bssrdf.profiles import cell_profiles
    from scatterlab.bssrdf.tabulated import table
    from scatterlab.materials.measured import material

    m = material("skin1").medium().channel(1)
    mfp = 1 / float(m.reduced_sigma_t)
    edges = np.array([0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]) * mfp  # from 0.5 mfp: no 1/r peak in a cell
    ref = simulate(m, incidence_deg=incidence, walks=64_000, radius_edges_m=np.concatenate([[0.0], edges]),
                   azimuth_bins=4, batches=16, seed=int(incidence))
    mean, error = (v[1:] for v in ref.exitance("total"))
    model = cell_profiles(m, ["tabulated"], incidence, edges, 4)["tabulated"]
    nodes = [table().node(k) for k in needed_nodes(m, incidence)]
    table_noise = max(float(np.median(n.error.sum(axis=2) / np.maximum(n.total.sum(axis=2), 1e-30))) for n in nodes)
    ratio = model / mean
    allowed = 4 * np.hypot(error / mean, table_noise) + 0.03
    assert np.all(np.abs(ratio - 1) < allowed), (np.round(ratio, 3), np.round(allowed, 3))
    assert model[2, 0] > model[2, 2]  # 2–3 mfp: forward (φ = 0) brighter than backward (φ = π)
