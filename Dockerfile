# The graspless web planner: `docker build -t graspless . && docker run -p 8080:8080 graspless`,
# then open http://127.0.0.1:8080.  tests/quality/test_docker.py lints this file and replays its
# install steps in a virtual environment (there is no Docker engine on the development machines).
FROM python:3.11-slim

# The package is installed non-editable, so it does not carry the checkout's assets/
# (the paper's scenarios and the meshes they use): they are copied beside it and named here.
ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    GRASPLESS_ASSETS=/opt/graspless/assets

WORKDIR /opt/graspless
COPY pyproject.toml README.md LICENSE /tmp/build/
COPY solver /tmp/build/solver
COPY app /tmp/build/app
COPY assets ./assets
# Only the installed package runs: the build tree is removed.
RUN pip install --no-cache-dir /tmp/build \
    && rm -rf /tmp/build \
    && useradd --system --uid 10001 --no-create-home --shell /usr/sbin/nologin graspless

# A numeric id, so that a runtime that cannot resolve names still runs it unprivileged.
USER 10001
EXPOSE 8080
CMD ["graspless", "serve", "--host", "0.0.0.0", "--port", "8080"]
