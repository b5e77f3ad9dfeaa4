# Defaults for the msk-opt chart. Redis and PostgreSQL are not part of it: point it at yours.
image:
  repository: msk-opt
  tag: ""            # default: the chart's appVersion
  pullPolicy: IfNotPresent

broker:
  # The Redis URL of the broker (and, unless resultBackend is set, of the results). Either
  # give it here (a Secret is made of it) or name an existing Secret holding it.
  url: redis://redis:6379/0
  resultBackend: ""  # default: the broker URL
  existingSecret: "" # a Secret with keys brokerUrl (and optionally resultBackend)
  queue: msk.simulations
  namespace: ""      # key prefix, for several deployments on one Redis

database:
  url: ""            # postgresql://... for the API and the coordinator (the API issue)
  existingSecret: "" # a Secret with key databaseUrl

worker:
  replicas: 2
  # processes per pod x simulation threads per process = the cores a pod asks for (and
  # is limited to); memory: per process (the model, MjData per thread, the interpreter)
  concurrency: 1
  threads: 4
  memoryPerProcessMi: 512
  # a message runs at most taskTimeLimitSeconds; a pod being stopped finishes it first
  taskTimeLimitSeconds: 600
  visibilityTimeoutSeconds: 3600
  # what one message may ask of a worker, whoever sent it (the API refuses specs over the
  # same step budget, so one value keeps them in agreement)
  maxStepsPerSimulation: 15000
  maxSimulationsPerMessage: 4096
  terminationGracePeriodSeconds: 660
  extraEnv: []
  nodeSelector: {}
  tolerations: []
  affinity: {}

coordinator:
  enabled: true
  replicas: 1
  resources:
    requests: {cpu: "1", memory: 1Gi}
    limits: {cpu: "2", memory: 2Gi}

api:
  enabled: true
  replicas: 1
  port: 8000
  # Host names the API answers to besides localhost (MSK_ALLOWED_HOSTS, comma-separated;
  # "*.example.org" for subdomains); empty: the pod's own name and addresses. Name the
  # Service and the Ingress host to reach it through them.
  allowedHosts: ""
  service:
    type: ClusterIP
    port: 80
  resources:
    requests: {cpu: 250m, memory: 512Mi}
    limits: {cpu: "1", memory: 1Gi}

# Optional autoscaling of the workers on the simulation queue's length (needs KEDA).
keda:
  enabled: false
  minReplicas: 0
  maxReplicas: 16
  # messages waiting per worker replica before another is added
  listLength: 2
  pollingInterval: 10
  cooldownPeriod: 300
  # host:port of the broker's Redis as KEDA reaches it
  redisAddress: redis:6379
  redisDatabase: 0
  # a TriggerAuthentication for a password-protected Redis, if any
  authenticationRef: ""

podSecurityContext:
  runAsNonRoot: true
  runAsUser: 10001
