"""The API's routers, one module per resource: health, samples, library, imports, takes."""

from gesticulate.server.routes import health, imports, library, samples, takes

ROUTERS = (health.router, samples.router, library.router, imports.router, takes.router)

__all__ = ["ROUTERS"]
