"""Test oracles: numpy (and Drake) reference implementations that only the
tests call, to check the compiled kernels and the systems against, one
module a stage.  They were beside the code they check; the package now holds
what runs.

    robot       leg Jacobian and joint velocities, rpy_to_rotation, skews,
                BallState, RobotModel with Drake's foot positions, Jacobians
                and bias accelerations
    ball        the ball coupling in numpy (J_b, A_b, K, A~), the inflated
                ball's cap height and Drake's series combination, the FEM
                ball's rotational inertia
    mpc         the single rigid body's continuous and discrete models, the
                condensed prediction by its definition, the ball-torque map,
                single-normal friction pyramids, the last plan's prediction
    feet        the swing curve at one phase
    wbic        Kim 2019's pass over a list of tasks
    reference   the path's acceleration by a central difference
    run         the fall monitor's reasons one at a time, the replay's
                surface decoder
"""
