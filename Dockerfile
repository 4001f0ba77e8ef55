# garment-fit batch in a container: Node's slim image and the installed package, nothing else.
#   npm pack                                  # writes garment-fit-<version>.tgz (prepack builds it)
#   docker build -t garment-fit .
#   docker run --rm -v "$PWD/catalogue:/data" garment-fit \
#     batch --garments /data/garments --bodies /data/bodies --out /data/fitted
# README.md "Batch at scale" runs it as a Kubernetes indexed Job; tests/package runs these
# same steps (in a clean folder, without Docker) on every test run.
FROM node:20-bookworm-slim
WORKDIR /opt/garment-fit
COPY garment-fit-*.tgz /tmp/
RUN npm install --omit=dev --no-audit --no-fund --no-update-notifier /tmp/garment-fit-*.tgz && rm /tmp/garment-fit-*.tgz && npm cache clean --force
ENV PATH=/opt/garment-fit/node_modules/.bin:$PATH
USER node
WORKDIR /data
ENTRYPOINT ["garment-fit"]
CMD ["--help"]
