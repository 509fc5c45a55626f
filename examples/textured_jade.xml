<!-- A translucent sphere painted by an artist: a checkerboard diffuse albedo (green jade and pale stone)
     with one diffuse mean free path, inverted per texel to σs, σa through the better dipole's R_d (ScatterLab's
     bssrdf material); any Mitsuba texture works, e.g. <texture type="bitmap"> with a painted albedo map.
     Run: python -c "import mitsuba as mi; mi.set_variant('llvm_ad_rgb'); import scatterlab.mitsuba;
                     mi.Bitmap(mi.render(mi.load_file('examples/textured_jade.xml'))).write('jade.exr')"
     (or mi.set_variant('llvm_ad_spectral'): the same scene, per wavelength) -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="width" value="320"/>
    <default name="height" value="240"/>

    <integrator type="sss_reference">
        <integer name="max_depth" value="16"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world"><lookat origin="0, -0.2, 0.07" target="0, 0, 0.02" up="0, 0, 1"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$width"/><integer name="height" value="$height"/>
            <rfilter type="box"/></film>
    </sensor>

    <shape type="sphere">
        <point name="center" x="0" y="0" z="0.02"/>
        <float name="radius" value="0.02"/>
        <bsdf type="bssrdf">
            <texture type="checkerboard" name="albedo">
                <rgb name="color0" value="0.25, 0.6, 0.3"/>
                <rgb name="color1" value="0.85, 0.82, 0.7"/>
                <transform name="to_uv"><scale x="6" y="3"/></transform>
            </texture>
            <rgb name="mfp" value="0.004, 0.003, 0.002"/>
            <float name="eta" value="1.6"/>
            <string name="model" value="better"/>
        </bsdf>
    </shape>

    <shape type="rectangle">
        <transform name="to_world"><scale value="0.5"/></transform>
        <bsdf type="roughplastic"><rgb name="diffuse_reflectance" value="0.35, 0.3, 0.25"/><float name="alpha" value="0.3"/></bsdf>
    </shape>

    <emitter type="point">
        <point name="position" x="0.15" y="-0.1" z="0.25"/>
        <rgb name="intensity" value="0.6, 0.6, 0.6"/>
    </emitter>
    <emitter type="envmap">
        <string name="filename" value="sky.exr"/>
        <float name="scale" value="0.4"/>
        <transform name="to_world"><rotate x="1" angle="90"/></transform>
    </emitter>
</scene>
