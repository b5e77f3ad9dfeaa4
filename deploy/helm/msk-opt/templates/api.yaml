{{- if .Values.api.enabled }}
apiVersion: apps/v1
kind: Deployment
metadata:
  name: {{ include "msk.fullname" . }}-api
  labels:
    {{- include "msk.labels" . | nindent 4 }}
    app.kubernetes.io/component: api
spec:
  replicas: {{ .Values.api.replicas }}
  selector:
    matchLabels:
      {{- include "msk.selector" . | nindent 6 }}
      app.kubernetes.io/component: api
  template:
    metadata:
      labels:
        {{- include "msk.labels" . | nindent 8 }}
        app.kubernetes.io/component: api
    spec:
      securityContext:
        {{- toYaml .Values.podSecurityContext | nindent 8 }}
      containers:
        - name: api
          image: {{ include "msk.image" . }}
          imagePullPolicy: {{ .Values.image.pullPolicy }}
          command: ["msk", "serve", "--host", "0.0.0.0", "--port", {{ .Values.api.port | quote }}]
          ports:
            - name: http
              containerPort: {{ .Values.api.port }}
          env:
            {{- include "msk.env" . | nindent 12 }}
            - name: MSK_DATABASE_URL
              valueFrom:
                secretKeyRef:
                  name: {{ .Values.database.existingSecret | default (include "msk.fullname" .) }}
                  key: databaseUrl
                  optional: true
            - name: MSK_ALLOWED_HOSTS
              value: {{ .Values.api.allowedHosts | quote }}
          readinessProbe:
            httpGet:
              path: /health
              port: http
              # the API answers only the hosts it is configured for (MSK_ALLOWED_HOSTS)
              httpHeaders:
                - name: Host
                  value: localhost
          resources:
            {{- toYaml .Values.api.resources | nindent 12 }}
---
apiVersion: v1
kind: Service
metadata:
  name: {{ include "msk.fullname" . }}-api
  labels:
    {{- include "msk.labels" . | nindent 4 }}
    app.kubernetes.io/component: api
spec:
  type: {{ .Values.api.service.type }}
  selector:
    {{- include "msk.selector" . | nindent 4 }}
    app.kubernetes.io/component: api
  ports:
    - name: http
      port: {{ .Values.api.service.port }}
      targetPort: http
{{- end }}
