apiVersion: apps/v1
kind: Deployment
metadata:
  name: {{ include "msk.fullname" . }}-worker
  labels:
    {{- include "msk.labels" . | nindent 4 }}
    app.kubernetes.io/component: worker
spec:
  {{- if not .Values.keda.enabled }}
  replicas: {{ .Values.worker.replicas }}
  {{- end }}
  selector:
    matchLabels:
      {{- include "msk.selector" . | nindent 6 }}
      app.kubernetes.io/component: worker
  template:
    metadata:
      labels:
        {{- include "msk.labels" . | nindent 8 }}
        app.kubernetes.io/component: worker
    spec:
      # longer than one message may run: a pod being stopped (scale-down, rollout) finishes
      # its batch under warm shutdown instead of losing it
      terminationGracePeriodSeconds: {{ .Values.worker.terminationGracePeriodSeconds }}
      securityContext:
        {{- toYaml .Values.podSecurityContext | nindent 8 }}
      containers:
        - name: worker
          image: {{ include "msk.image" . }}
          imagePullPolicy: {{ .Values.image.pullPolicy }}
          command: ["msk", "worker", "--concurrency", {{ .Values.worker.concurrency | quote }}]
          env:
            {{- include "msk.env" . | nindent 12 }}
            - name: MSK_WORKER_THREADS
              value: {{ .Values.worker.threads | quote }}
            {{- with .Values.worker.extraEnv }}
            {{- toYaml . | nindent 12 }}
            {{- end }}
          resources:
            requests:
              cpu: {{ mul .Values.worker.concurrency .Values.worker.threads | quote }}
              memory: {{ printf "%dMi" (mul .Values.worker.concurrency .Values.worker.memoryPerProcessMi) }}
            limits:
              cpu: {{ mul .Values.worker.concurrency .Values.worker.threads | quote }}
              memory: {{ printf "%dMi" (mul .Values.worker.concurrency .Values.worker.memoryPerProcessMi) }}
          livenessProbe:
            exec:
              command: ["sh", "-c", "celery -A msk_worker.app inspect ping -d celery@$HOSTNAME --timeout 10"]
            initialDelaySeconds: 30
            periodSeconds: 60
            timeoutSeconds: 20
            failureThreshold: 3
      {{- with .Values.worker.nodeSelector }}
      nodeSelector:
        {{- toYaml . | nindent 8 }}
      {{- end }}
      {{- with .Values.worker.tolerations }}
      tolerations:
        {{- toYaml . | nindent 8 }}
      {{- end }}
      {{- with .Values.worker.affinity }}
      affinity:
        {{- toYaml . | nindent 8 }}
      {{- end }}
