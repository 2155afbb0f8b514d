"""``suspensim app``: serve the simulation system (HTTP API and browser page)."""

from __future__ import annotations

import ipaddress

import click

from .._checks import optional_import
from . import cli

__all__ = ["app"]


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


@cli.command()
@click.option("--host", default="127.0.0.1", show_default=True,
              help="Address to listen on (loopback by default: only this machine).")
@click.option("--port", type=click.IntRange(1, 65535), default=8050, show_default=True,
              help="TCP port.")
@click.option("--max-work", type=click.IntRange(min=1), default=None,
              help="Car-steps one request may cost (default 20,000,000).")
def app(host, port, max_work):
    """Start the browser app and its HTTP API (spec at /openapi.json).

    \b
    Example:
      suspensim app --port 8050      # then open http://127.0.0.1:8050
    """
    try:
        uvicorn = optional_import("uvicorn", "web", "the app")
        optional_import("fastapi", "web", "the app")
        from ..web import WebConfig, create_app
    except ImportError as exc:
        raise click.ClickException(str(exc)) from None
    config = WebConfig() if max_work is None else WebConfig(max_work=max_work)
    shown = f"[{host}]" if ":" in host else host
    reach = ("loopback only: other machines cannot connect" if _is_loopback(host)
             else "reachable from other machines: there is no authentication")
    click.echo(f"suspensim app: serving on http://{shown}:{port} ({reach}); "
               "API spec at /openapi.json; Ctrl+C stops it")
    uvicorn.run(create_app(config), host=host, port=port, log_level="warning")
