"""The TLAC tuning dashboard (Dash): ``create_app(settings)`` builds it, ``tlac app`` serves it.

Layout of the package: ``services`` is the only door to tlac_core; ``figures`` the pure figure
builders; ``views`` one module per tab (plus the control panel, the preview strip, the job
controls and the exports) with thin callbacks; ``ids`` every component id; ``jobs`` the
background-job manager and job records; ``layout`` the page; ``settings`` the app's settings;
``main`` the app factory and the WSGI ``server``; ``cli`` the ``tlac app`` sub-command.

Importing the package is cheap (the ``tlac`` command loads ``app.cli`` for every sub-command);
``create_app`` is imported on first use.
"""

__all__ = ["create_app"]


def __getattr__(name: str):
    if name == "create_app":
        from app.main import create_app

        return create_app
    raise AttributeError(name)
