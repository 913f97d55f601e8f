"""The API's routers, one module per resource: health, samples, library, imports, takes, idle."""

from gesticulate.server.routes import health, idle, imports, library, samples, takes

ROUTERS = (health.router, samples.router, library.router, imports.router, takes.router, idle.router)

__all__ = ["ROUTERS"]
