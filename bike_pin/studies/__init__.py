"""Studies built on the scenarios: gait maps (sweep), gait optimization (optimize), ...

Each study lives in its own module and consumes the layers below it (model,
dynamics, controllers, scenarios); nothing below imports a study.
"""
