# The TCFPP service image: one image for the API (`tcfpp serve`) and the workers
# (`tcfpp worker`); docker-compose.yml runs both against a Redis container.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    OMP_NUM_THREADS=1

WORKDIR /app

# torch is pinned exactly, as in ./dev (a looser pin would pull a multi-GB CUDA build).
RUN pip install "torch==2.13.0"

COPY pyproject.toml README.md ./
COPY tcfpp_core ./tcfpp_core
COPY services ./services
COPY api ./api
COPY worker ./worker
COPY cli ./cli
# EXTRAS="[monitor]" adds Flower (the compose file's optional "flower" service).
ARG EXTRAS=""
RUN pip install ".${EXTRAS}" && useradd --create-home --uid 10001 tcfpp

USER tcfpp
EXPOSE 8000
# TCFPP_REDIS_URL must be set (compose does): with it, `tcfpp serve` runs the API alone.
ENV TCFPP_HOST=0.0.0.0 TCFPP_PORT=8000
CMD ["tcfpp", "serve"]
