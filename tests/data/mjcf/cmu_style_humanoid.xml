<!-- A CMU-style MuJoCo humanoid written for manikin's tests (see README.md in this folder).
     Modelled on the structure of dm_control's humanoid_CMU: a Y-up skeleton turned Z-up by the
     root's euler, bodies named after the CMU/ASF bones, 1 to 3 hinges per body about the body's
     X, Y and Z axes. Dimensions are manikin's own (an adult of about 1.7 m). -->
<mujoco model="cmu_style_humanoid">
  <compiler angle="degree" eulerseq="xyz" autolimits="true"/>
  <option timestep="0.002"/>

  <default class="main">
    <joint limited="true" damping="1" stiffness="0.1" armature="0.01"/>
    <geom friction="0.7"/>
    <default class="humanoid">
      <geom type="capsule" size="0.03 0.1"/>
      <default class="stiff_low"><joint stiffness="0.5" damping="4"/></default>
      <default class="stiff_medium"><joint stiffness="10" damping="5"/></default>
      <default class="stiff_high"><joint stiffness="30" damping="10"/></default>
      <default class="touch"><site group="3" size="0.01"/></default>
      <default class="twist_z"><joint axis="0 0 1" range="-30 30"/></default>
    </default>
  </default>

  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.2"/>
    <body name="root" childclass="humanoid" pos="0 0 0.98" euler="90 0 0">
      <site name="root_site" size="0.01"/>
      <freejoint name="root"/>
      <geom name="root_geom" size="0.09 0.06" pos="0 -0.05 0" quat="1 0 -1 0"/>
      <body name="lhipjoint">
        <body name="lfemur" pos="0.1 -0.09 0.05" quat="1 0 0 0.17">
          <joint name="lfemurrz" axis="0 0 1" range="-60 70" class="stiff_medium"/>
          <joint name="lfemurry" axis="0 1 0" range="-70 70" class="stiff_medium"/>
          <joint name="lfemurrx" axis="1 0 0" range="-160 20" class="stiff_medium"/>
          <geom name="lfemur" size="0.06 0.17" pos="0 -0.2 0" quat="1 -1 0 0"/>
          <body name="ltibia" pos="0 -0.4 0">
            <joint name="ltibiarx" axis="1 0 0" range="1 170" class="stiff_low"/>
            <geom name="ltibia" size="0.04 0.18" pos="0 -0.2 0" quat="1 -1 0 0"/>
            <body name="lfoot" pos="0 -0.41 0" quat="0.707107 -0.707107 0 0">
              <site name="lfoot_touch" type="box" pos="0 -0.02 -0.025" size="0.04 0.08 0.02" euler="10 0 0" class="touch"/>
              <joint name="lfootrz" axis="0 0 1" range="-70 20" class="stiff_medium"/>
              <joint name="lfootrx" axis="1 0 0" range="-45 90" class="stiff_medium"/>
              <geom name="lfoot" size="0.025 0.06" pos="0 -0.03 -0.01" euler="100 0 0"/>
              <body name="ltoes" pos="0 -0.105 -0.023">
                <joint name="ltoesrx" axis="1 0 0" range="-90 20"/>
                <geom name="ltoes" type="sphere" size="0.02" pos="0 -0.005 -0.01"/>
                <site name="ltoes_tip" pos="0 -0.03 -0.01" class="touch"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="rhipjoint">
        <body name="rfemur" pos="-0.1 -0.09 0.05" quat="1 0 0 -0.17">
          <joint name="rfemurrz" axis="0 0 1" range="-70 60" class="stiff_medium"/>
          <joint name="rfemurry" axis="0 1 0" range="-70 70" class="stiff_medium"/>
          <joint name="rfemurrx" axis="1 0 0" range="-160 20" class="stiff_medium"/>
          <geom name="rfemur" size="0.06 0.17" pos="0 -0.2 0" quat="1 -1 0 0"/>
          <body name="rtibia" pos="0 -0.4 0">
            <joint name="rtibiarx" axis="1 0 0" range="1 170" class="stiff_low"/>
            <geom name="rtibia" size="0.04 0.18" pos="0 -0.2 0" quat="1 -1 0 0"/>
            <body name="rfoot" pos="0 -0.41 0" quat="0.707107 -0.707107 0 0">
              <site name="rfoot_touch" type="box" pos="0 -0.02 -0.025" size="0.04 0.08 0.02" euler="10 0 0" class="touch"/>
              <joint name="rfootrz" axis="0 0 1" range="-20 70" class="stiff_medium"/>
              <joint name="rfootrx" axis="1 0 0" range="-45 90" class="stiff_medium"/>
              <geom name="rfoot" size="0.025 0.06" pos="0 -0.03 -0.01" euler="100 0 0"/>
              <body name="rtoes" pos="0 -0.105 -0.023">
                <joint name="rtoesrx" axis="1 0 0" range="-90 20"/>
                <geom name="rtoes" type="sphere" size="0.02" pos="0 -0.005 -0.01"/>
                <site name="rtoes_tip" pos="0 -0.03 -0.01" class="touch"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="lowerback">
        <joint name="lowerbackrz" class="twist_z"/>
        <joint name="lowerbackry" axis="0 1 0" range="-30 30" class="stiff_high"/>
        <joint name="lowerbackrx" axis="1 0 0" range="-20 45" class="stiff_high"/>
        <geom name="lowerback" size="0.065 0.055" pos="0 0.056 0.03" quat="1 0 1 0"/>
        <body name="upperback" pos="0 0.1 -0.01">
          <joint name="upperbackrz" class="twist_z"/>
          <joint name="upperbackry" axis="0 1 0" range="-30 30" class="stiff_high"/>
          <joint name="upperbackrx" axis="1 0 0" range="-20 45" class="stiff_high"/>
          <geom name="upperback" size="0.06 0.06" pos="0 0.06 0.02" quat="1 0 1 0"/>
          <body name="thorax" pos="0 0.11 0.001">
            <joint name="thoraxrz" class="twist_z"/>
            <joint name="thoraxry" axis="0 1 0" range="-30 30" class="stiff_high"/>
            <joint name="thoraxrx" axis="1 0 0" range="-20 45" class="stiff_high"/>
            <geom name="thorax" size="0.08 0.07" pos="0 0.05 0" quat="1 0 1 0"/>
            <body name="lowerneck" pos="0 0.11 0.005">
              <joint name="lowerneckrz" class="twist_z"/>
              <joint name="lowerneckry" axis="0 1 0" range="-30 30" class="stiff_medium"/>
              <joint name="lowerneckrx" axis="1 0 0" range="-20 45" class="stiff_medium"/>
              <geom name="lowerneck" size="0.05 0.02" pos="0 0.04 -0.02" quat="1 1 0 0"/>
              <body name="upperneck" pos="0 0.09 0.01">
                <joint name="upperneckrz" class="twist_z"/>
                <joint name="upperneckry" axis="0 1 0" range="-30 30" class="stiff_medium"/>
                <joint name="upperneckrx" axis="1 0 0" range="-20 45" class="stiff_medium"/>
                <geom name="upperneck" size="0.05 0.03" pos="0 0.05 0" quat="0.8 1 0 0"/>
                <body name="head" pos="0 0.09 0">
                  <joint name="headrz" class="twist_z"/>
                  <joint name="headry" axis="0 1 0" range="-30 30" class="stiff_medium"/>
                  <joint name="headrx" axis="1 0 0" range="-20 45" class="stiff_medium"/>
                  <geom name="head" size="0.085 0.035" pos="0 0.11 0.03" quat="1 0.9 0 0"/>
                  <site name="head_top" pos="0 0.2 0.02"/>
                </body>
              </body>
            </body>
            <body name="lclavicle" pos="0 0.11 0.005">
              <joint name="lclaviclerz" axis="0 0 1" range="0 20" class="stiff_high"/>
              <joint name="lclaviclery" axis="0 1 0" range="-20 10" class="stiff_high"/>
              <geom name="lclavicle" size="0.04 0.08" pos="0.09 0.05 -0.01" quat="1 0 -1 -0.4"/>
              <body name="lhumerus" pos="0.18 0.075 0.01" quat="0.18 0.68 -0.68 0.18">
                <joint name="lhumerusrz" axis="0 0 1" range="-90 90" class="stiff_low"/>
                <joint name="lhumerusry" axis="0 1 0" range="-90 90" class="stiff_low"/>
                <joint name="lhumerusrx" axis="1 0 0" range="-60 90" class="stiff_low"/>
                <geom name="lhumerus" size="0.035 0.12" pos="0 -0.14 0" quat="1 -1 0 0"/>
                <body name="lradius" pos="0 -0.28 0">
                  <joint name="lradiusrx" axis="1 0 0" range="-10 170" class="stiff_low"/>
                  <geom name="lradius" size="0.03 0.07" pos="0 -0.08 0" quat="1 -1 0 0"/>
                  <body name="lwrist" pos="0 -0.17 0" quat="-0.5 0 0.866 0">
                    <joint name="lwristry" axis="0 1 0" range="-180 0"/>
                    <geom name="lwrist" size="0.025 0.03" pos="0 -0.02 0" quat="0 0 -1 -1"/>
                    <body name="lhand" pos="0 -0.08 0">
                      <joint name="lhandrz" axis="0 0 1" range="-45 45"/>
                      <joint name="lhandrx" axis="1 0 0" range="-90 90"/>
                      <geom name="lhand" type="ellipsoid" size="0.048 0.02 0.06" pos="0 -0.047 0" quat="0 0 -1 -1"/>
                      <body name="lfingers" pos="0 -0.08 0">
                        <joint name="lfingersrx" axis="1 0 0" range="0 90"/>
                        <geom name="lfingers" size="0.01 0.04" pos="0 -0.05 0" quat="1 -1 0 0"/>
                        <site name="lfingers_tip" pos="0 -0.09 0"/>
                      </body>
                      <body name="lthumb" pos="-0.02 -0.03 0" quat="0.92388 0 0 -0.382683">
                        <joint name="lthumbrz" axis="0 0 1" range="-45 45"/>
                        <joint name="lthumbrx" axis="1 0 0" range="0 90"/>
                        <geom name="lthumb" size="0.012 0.04" pos="0 -0.06 0" quat="0 0 -1 -1"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
            <body name="rclavicle" pos="0 0.11 0.005">
              <joint name="rclaviclerz" axis="0 0 1" range="-20 0" class="stiff_high"/>
              <joint name="rclaviclery" axis="0 1 0" range="-10 20" class="stiff_high"/>
              <geom name="rclavicle" size="0.04 0.08" pos="-0.09 0.05 -0.01" quat="1 0 -1 0.4"/>
              <body name="rhumerus" pos="-0.18 0.075 0.01" quat="0.18 0.68 0.68 -0.18">
                <joint name="rhumerusrz" axis="0 0 1" range="-90 90" class="stiff_low"/>
                <joint name="rhumerusry" axis="0 1 0" range="-90 90" class="stiff_low"/>
                <joint name="rhumerusrx" axis="1 0 0" range="-60 90" class="stiff_low"/>
                <geom name="rhumerus" size="0.035 0.12" pos="0 -0.14 0" quat="1 -1 0 0"/>
                <body name="rradius" pos="0 -0.28 0">
                  <joint name="rradiusrx" axis="1 0 0" range="-10 170" class="stiff_low"/>
                  <geom name="rradius" size="0.03 0.07" pos="0 -0.08 0" quat="1 -1 0 0"/>
                  <body name="rwrist" pos="0 -0.17 0" quat="-0.5 0 -0.866 0">
                    <joint name="rwristry" axis="0 1 0" range="-180 0"/>
                    <geom name="rwrist" size="0.025 0.03" pos="0 -0.02 0" quat="0 0 1 1"/>
                    <body name="rhand" pos="0 -0.08 0">
                      <joint name="rhandrz" axis="0 0 1" range="-45 45"/>
                      <joint name="rhandrx" axis="1 0 0" range="-90 90"/>
                      <geom name="rhand" type="ellipsoid" size="0.048 0.02 0.06" pos="0 -0.047 0" quat="0 0 1 1"/>
                      <body name="rfingers" pos="0 -0.08 0">
                        <joint name="rfingersrx" axis="1 0 0" range="0 90"/>
                        <geom name="rfingers" size="0.01 0.04" pos="0 -0.05 0" quat="1 -1 0 0"/>
                        <site name="rfingers_tip" pos="0 -0.09 0"/>
                      </body>
                      <body name="rthumb" pos="0.02 -0.03 0" quat="0.92388 0 0 0.382683">
                        <joint name="rthumbrz" axis="0 0 1" range="-45 45"/>
                        <joint name="rthumbrx" axis="1 0 0" range="0 90"/>
                        <geom name="rthumb" size="0.012 0.04" pos="0 -0.06 0" quat="0 0 1 1"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="lclavicle" body2="rclavicle"/>
  </contact>

  <actuator>
    <motor name="headrx" joint="headrx" gear="20"/>
    <motor name="lfemurrx" joint="lfemurrx" gear="120"/>
    <motor name="rfemurrx" joint="rfemurrx" gear="120"/>
  </actuator>
</mujoco>
