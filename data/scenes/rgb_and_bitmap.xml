<scene version="3.0.0">
    <!-- One light (FL11, the example scene's .spd), one RGB material (what Mitsuba renders:
         its sigmoid spectrum) and one bitmap-textured material, which the planner lists as
         unused (make demo-plan plans it). -->
    <integrator type="path"/>
    <sensor type="orthographic">
        <transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
        <film type="specfilm"><integer name="width" value="40"/><integer name="height" value="20"/></film>
    </sensor>
    <shape type="rectangle" id="lamp_fl11">
        <transform name="to_world"><translate value="0, 0, 4"/></transform>
        <emitter type="area"><spectrum name="radiance" filename="fl11.spd"/></emitter>
    </shape>
    <shape type="rectangle" id="patch_rgb">
        <transform name="to_world"><translate value="-1, 0, 0"/></transform>
        <bsdf type="diffuse" id="mat_rgb"><rgb name="reflectance" value="0.7, 0.2, 0.1"/></bsdf>
    </shape>
    <shape type="rectangle" id="patch_bitmap">
        <transform name="to_world"><translate value="1, 0, 0"/></transform>
        <bsdf type="diffuse" id="mat_bitmap">
            <texture type="bitmap" name="reflectance"><string name="filename" value="wood.png"/></texture>
        </bsdf>
    </shape>
</scene>
