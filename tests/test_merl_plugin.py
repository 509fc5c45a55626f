"""The ``merl`` Mitsuba plugin: its look-ups are numpy's, its sampling passes χ², a furnace returns the
table's reflectance, a tabulated Mitsuba BSDF renders as the BSDF, importance sampling cuts variance."""

from __future__ import annotations

import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.brdf.analysis import bihemispherical_reflectance
from scatterlab.brdf.merl import write_merl
from scatterlab.brdf.synthetic import PRESETS
from scatterlab.render.scenes.specs import EnvironmentSpec, OrbitLightSpec
from scatterlab.render.scenes.brdf_sphere import BRDFSphereScene, furnace_reflectance, load_scene

pytestmark = pytest.mark.slow

ROUGHPLASTIC = {"type": "roughplastic", "distribution": "ggx", "alpha": 0.2,
                "diffuse_reflectance": {"type": "rgb", "value": [0.6, 0.3, 0.1]}}


def _mi():
    from scatterlab.render.plugins import register

    return register()


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("merl")
    paths = {name: write_merl(PRESETS[name].table(name), folder / f"{name}.binary")
             for name in ("red-plastic", "polished-steel", "white-lambert")}
    _mi()
    from scatterlab.render.merl.from_mitsuba import tabulate_bsdf

    paths["roughplastic"] = write_merl(tabulate_bsdf(ROUGHPLASTIC), folder / "roughplastic.binary")
    return paths


def _directions(rng, count):
    v = rng.normal(size=(count, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    v[:, 2] = np.abs(v[:, 2])
    return v


@pytest.mark.parametrize("interpolation", ["trilinear", "nearest"])
def test_the_plugin_looks_up_what_numpy_does(files, interpolation):
    mi = _mi()
    from scatterlab.brdf.merl import read_merl
    from scatterlab.render.merl.lookup import TableLookup

    table = read_merl(files["red-plastic"])
    rng = np.random.default_rng(1)
    wi, wo = _directions(rng, 20_000), _directions(rng, 20_000)
    lookup = TableLookup(table, interpolation=interpolation, rgb="raw")
    f = np.array(lookup(mi.Vector3f(*wi.T.astype(np.float32)), mi.Vector3f(*wo.T.astype(np.float32)))).T
    expected = table.lookup(wi, wo, interpolation)
    relative = np.abs(f - expected) / np.maximum(expected, 1e-3)
    # float32 directions: a pair on a bin boundary may fall into the neighbour in nearest mode
    assert np.percentile(relative, 99.9) < 1e-4 and np.mean(relative > 1e-3) < 1e-3


@pytest.mark.parametrize("name,sampling", [("red-plastic", "tabulated"), ("polished-steel", "tabulated"),
                                           ("white-lambert", "tabulated"), ("red-plastic", "cosine")])
@pytest.mark.parametrize("theta_i", [0.2, 0.9, 1.35])
def test_sample_and_pdf_agree_by_chi_square(files, name, sampling, theta_i):
    mi = _mi()
    from mitsuba.chi2 import BSDFAdapter, ChiSquareTest, SphericalDomain

    extra = f'<string name="filename" value="{files[name]}"/><string name="sampling" value="{sampling}"/>'
    wi = mi.ScalarVector3f(np.sin(theta_i), 0.0, np.cos(theta_i))
    sample_func, pdf_func = BSDFAdapter("merl", extra, wi=wi)
    test = ChiSquareTest(domain=SphericalDomain(), sample_func=sample_func, pdf_func=pdf_func, sample_dim=3,
                         res=101, ires=32, seed=3)
    assert test.run(), test.messages


def _furnace(path, sampling, passes=8, spp=16, size=96):
    mi = _mi()
    description = BRDFSphereScene(material_file=str(path), rgb="raw", sampling=sampling, environment=EnvironmentSpec(radiance=1.0),
                                  light=OrbitLightSpec("none"), projection="orthographic", max_depth=2)
    scene = load_scene(description, size, size)
    images = np.array([np.asarray(mi.render(scene, spp=spp, seed=k)) for k in range(passes)])
    return images, np.array([furnace_reflectance(image) for image in images])


@pytest.mark.parametrize("name", ["red-plastic", "white-lambert"])
def test_a_white_furnace_sphere_returns_the_bihemispherical_reflectance(files, name):
    from scatterlab.brdf.merl import read_merl

    _, estimates = _furnace(files[name], "tabulated")
    rendered, rendered_se = estimates.mean(axis=0), estimates.std(axis=0, ddof=1) / np.sqrt(len(estimates))
    reference = bihemispherical_reflectance(read_merl(files[name]), samples=400_000, seed=5)
    # the image's edge pixels are area-weighted by the box filter: the disk's area is exact to ~1e-4
    sigma = np.sqrt(rendered_se**2 + reference.standard_error**2) + 2e-4
    assert np.all(np.abs(rendered - reference.value) < 4 * sigma), (rendered, reference)


def test_tabulated_importance_sampling_has_four_times_less_variance_on_a_glossy_table(files):
    tabulated, _ = _furnace(files["polished-steel"], "tabulated", passes=4, spp=4, size=64)
    cosine, _ = _furnace(files["polished-steel"], "cosine", passes=4, spp=4, size=64)
    ratio = cosine.var(axis=0, ddof=1).mean() / tabulated.var(axis=0, ddof=1).mean()
    assert ratio > 4.0, ratio


def test_a_tabulated_roughplastic_renders_as_roughplastic(files):
    mi = _mi()
    description = BRDFSphereScene(material_file=str(files["roughplastic"]), rgb="raw")
    passes = 12

    def blocks(bsdf):
        scene = load_scene(description, 64, 64, bsdf=bsdf)
        images = np.array([np.asarray(mi.render(scene, spp=16, seed=100 + k)) for k in range(passes)])
        return images.reshape(passes, 8, 8, 8, 8, 3).mean(axis=(2, 4))

    merl, reference = blocks(None), blocks(ROUGHPLASTIC)
    se = np.sqrt(merl.var(axis=0, ddof=1) / passes + reference.var(axis=0, ddof=1) / passes)
    difference = merl.mean(axis=0) - reference.mean(axis=0)
    lit = reference.mean(axis=0) > 1e-3
    # 192 block means: |z| < 4.5 everywhere (a 3e-4 chance under the null), plus the tabulation's bias
    assert np.all(np.abs(difference[lit]) < 4.5 * se[lit] + 0.005 * reference.mean(axis=0)[lit])
    assert abs(difference.sum() / reference.mean(axis=0).sum()) < 2e-3


def test_xml_scenes_load_the_plugin(files, tmp_path):
    mi = _mi()
    xml = f"""<scene version="3.0.0">
      <integrator type="path"><integer name="max_depth" value="3"/></integrator>
      <sensor type="perspective"><float name="fov" value="30"/>
        <transform name="to_world"><lookat origin="0, -5, 1" target="0, 0, 0" up="0, 0, 1"/></transform>
        <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/></film>
      </sensor>
      <shape type="sphere"><bsdf type="merl"><string name="filename" value="{files['red-plastic']}"/></bsdf></shape>
      <emitter type="constant"><rgb name="radiance" value="1, 1, 1"/></emitter>
    </scene>"""
    path = tmp_path / "scene.xml"
    path.write_text(xml)
    image = np.asarray(mi.render(mi.load_file(str(path)), spp=8))
    centre = image[12:20, 12:20].mean(axis=(0, 1))
    assert np.all(np.isfinite(image)) and centre[0] > 2 * centre[2] and 0.2 < centre[0] < 1.0


@pytest.mark.parametrize("properties,message", [
    ({}, "needs a filename"),
    ({"filename": "missing.binary"}, "cannot read MERL file"),
    ({"sampling": "uniform"}, "sampling must be one of tabulated, cosine"),
    ({"interpolation": "cubic"}, "interpolation must be one of trilinear, nearest"),
    ({"rgb": "xyz"}, "rgb must be one of srgb, raw"),
])
def test_bad_plugin_parameters_are_clear_errors(files, properties, message):
    from scatterlab.render.plugins import load_error

    mi = _mi()
    bsdf = {"type": "merl", **({"filename": str(files["white-lambert"])} if properties else {}), **properties}
    with pytest.raises(RuntimeError) as failure:
        mi.load_dict(bsdf)
    assert message in str(load_error(failure.value))


def test_bad_sphere_scenes_are_clear_errors():
    with pytest.raises(ScatterLabError, match="scene.sampling must be one of tabulated, cosine"):
        BRDFSphereScene(sampling="uniform")
    with pytest.raises(ScatterLabError, match="no light"):
        BRDFSphereScene(environment=EnvironmentSpec(), light=OrbitLightSpec("none"))
    with pytest.raises(ScatterLabError, match="no material_file"):
        BRDFSphereScene().material()


def test_environment_maps_have_their_top_row_at_the_zenith(tmp_path):
    mi = _mi()
    from scatterlab.exr import write_exr
    from scatterlab.render.scenes.building import environment_map

    image = np.zeros((32, 64, 3), np.float32)
    image[:16] = 1.0  # sky bright, ground dark
    path = write_exr(tmp_path / "sky.exr", image)
    scene = mi.load_dict({"type": "scene", "sky": environment_map(mi, str(path), 2.0)})
    emitter = scene.emitters()[0]
    si = mi.SurfaceInteraction3f()
    for direction, expected in (((0, 0, -1), 2.0), ((0, 0, 1), 0.0), ((0.3, 0.2, -0.93), 2.0)):
        si.wi = mi.Vector3f(*direction)  # wi points away from the emitter: -wi is the viewing direction
        assert np.allclose(np.array(emitter.eval(si)).ravel(), expected, atol=1e-3), direction
