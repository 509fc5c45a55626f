<!-- A test scene the integrators were not tuned to: a smooth glass sphere (η 1.5) holding an absorbing,
     strongly chromatic medium (σs 1, 3, 9 and σt 1.02, 3.33, 12.9 per unit length), resting on a grey
     diffuse floor under a tilted area light and a dim sky. tests/test_volpath_mnee.py renders it with
     volpath_mnee and Mitsuba's volpathmis and compares the sphere's mean per channel. -->
<scene version="3.0.0">
    <default name="integrator" value="volpath_mnee"/>
    <default name="spp" value="16"/>
    <integrator type="$integrator">
        <integer name="max_depth" value="-1"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world"><lookat origin="0, -4.2, 1.4" target="0, 0, 0.9" up="0, 0, 1"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="24"/>
            <rfilter type="box"/></film>
    </sensor>
    <shape type="sphere">
        <point name="center" x="0" y="0" z="1"/>
        <float name="radius" value="0.9"/>
        <bsdf type="dielectric"><float name="int_ior" value="1.5"/><float name="ext_ior" value="1.0"/></bsdf>
        <medium type="homogeneous" name="interior">
            <rgb name="sigma_t" value="0.07935, 0.25943, 1.0"/>
            <rgb name="albedo" value="0.98, 0.9, 0.7"/>
            <float name="scale" value="12.855"/>
            <phase type="hg"><float name="g" value="0.7"/></phase>
        </medium>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="6"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.5, 0.5"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.6"/><lookat origin="1.5, -1.5, 3.5" target="0, 0, 1" up="0, 0, 1"/></transform>
        <emitter type="area"><rgb name="radiance" value="10, 10, 10"/></emitter>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.1, 0.1, 0.1"/></emitter>
</scene>
