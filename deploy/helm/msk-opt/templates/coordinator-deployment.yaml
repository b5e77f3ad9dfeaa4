{{- if .Values.coordinator.enabled }}
# Runs the SQP of queued jobs and fans their simulations out to the workers.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: {{ include "msk.fullname" . }}-coordinator
  labels:
    {{- include "msk.labels" . | nindent 4 }}
    app.kubernetes.io/component: coordinator
spec:
  replicas: {{ .Values.coordinator.replicas }}
  selector:
    matchLabels:
      {{- include "msk.selector" . | nindent 6 }}
      app.kubernetes.io/component: coordinator
  template:
    metadata:
      labels:
        {{- include "msk.labels" . | nindent 8 }}
        app.kubernetes.io/component: coordinator
    spec:
      securityContext:
        {{- toYaml .Values.podSecurityContext | nindent 8 }}
      containers:
        - name: coordinator
          image: {{ include "msk.image" . }}
          imagePullPolicy: {{ .Values.image.pullPolicy }}
          command: ["msk", "coordinator"]
          env:
            {{- include "msk.env" . | nindent 12 }}
            - name: MSK_DATABASE_URL
              valueFrom:
                secretKeyRef:
                  name: {{ .Values.database.existingSecret | default (include "msk.fullname" .) }}
                  key: databaseUrl
                  optional: true
          resources:
            {{- toYaml .Values.coordinator.resources | nindent 12 }}
{{- end }}
