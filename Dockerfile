# The graspless web planner: `docker build -t graspless . && docker run -p 8080:8080 graspless`,
# then open http://127.0.0.1:8080.  tests/quality/test_docker.py lints this file and replays its
# steps in a virtual environment (there is no Docker engine on the development machines).

# Stage 1: the sdist and the wheel, as `python -m build` makes them for PyPI (the wheel is
# built from the sdist, and carries the presets of assets/ as solver/assets).
FROM python:3.11-slim AS wheel
ENV PIP_DISABLE_PIP_VERSION_CHECK=1
WORKDIR /src
COPY pyproject.toml README.md LICENSE ./
COPY solver ./solver
COPY app ./app
COPY assets ./assets
RUN pip install --no-cache-dir build==1.6.1 \
    && python -m build --outdir /dist .

# Stage 2: only the installed wheel runs (no build tree, no checkout).
FROM python:3.11-slim
ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1
COPY --from=wheel /dist /tmp/dist
RUN pip install --no-cache-dir /tmp/dist/*.whl \
    && rm -rf /tmp/dist \
    && useradd --system --uid 10001 --no-create-home --shell /usr/sbin/nologin graspless

# A numeric id, so that a runtime that cannot resolve names still runs it unprivileged.
USER 10001
WORKDIR /opt/graspless
EXPOSE 8080
CMD ["graspless", "serve", "--host", "0.0.0.0", "--port", "8080"]
