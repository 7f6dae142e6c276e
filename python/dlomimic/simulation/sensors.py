"""The depth-sensor models a simulated camera can be (`dlomimic.simulation.SimCamera(sensor=...)`,
`PerturbationModel(sensor=...)`): a table with no dependency, so that the error model and the
command line read it without loading the simulator."""

__all__ = ["SENSOR_PRESETS"]

#: Named depth-sensor models for `SimCamera(sensor=...)` (docs/simulation.md#the-simulated-camera):
#: "kinect_v1", the paper's Microsoft Kinect (structured light): axial noise 1.2 mm + 1.9 mm/m^2
#: (z - 0.4 m)^2 (Nguyen, Izadi, Lovell, "Modeling Kinect Sensor Noise for Improved 3D
#: Reconstruction and Tracking", 3DIMPVT 2012, for surfaces within 60 degrees of the optical axis),
#: depth quantised in disparity, 1/8 pixel of disparity at f = 580 px and a 75 mm baseline:
#: 1/z in steps of 0.125 / (580 * 0.075) = 2.874e-3 1/m (7 cm steps at 5 m as Khoshelham and
#: Elberink, "Accuracy and Resolution of Kinect Depth Data for Indoor Mapping Applications",
#: Sensors 12(2), 2012, measured). Holes and misregistration have no published figure for this
#: scene; they stay options of their own.
SENSOR_PRESETS = {
    "kinect_v1": {"depth_noise": 0.0012, "noise_growth": 0.0019, "noise_origin": 0.4,
                  "disparity_step": 0.125 / (580.0 * 0.075)},
}
