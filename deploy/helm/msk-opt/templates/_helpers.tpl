{{- define "msk.name" -}}
{{- .Chart.Name | trunc 63 | trimSuffix "-" -}}
{{- end -}}

{{- define "msk.fullname" -}}
{{- printf "%s-%s" .Release.Name .Chart.Name | trunc 63 | trimSuffix "-" -}}
{{- end -}}

{{- define "msk.labels" -}}
app.kubernetes.io/name: {{ include "msk.name" . }}
app.kubernetes.io/instance: {{ .Release.Name }}
app.kubernetes.io/version: {{ .Chart.AppVersion | quote }}
app.kubernetes.io/managed-by: {{ .Release.Service }}
app.kubernetes.io/part-of: msk-opt
helm.sh/chart: {{ printf "%s-%s" .Chart.Name .Chart.Version | replace "+" "_" }}
{{- end -}}

{{- define "msk.selector" -}}
app.kubernetes.io/name: {{ include "msk.name" . }}
app.kubernetes.io/instance: {{ .Release.Name }}
{{- end -}}

{{- define "msk.image" -}}
{{ .Values.image.repository }}:{{ .Values.image.tag | default .Chart.AppVersion }}
{{- end -}}

{{- define "msk.secretName" -}}
{{- .Values.broker.existingSecret | default (include "msk.fullname" .) -}}
{{- end -}}

{{- define "msk.env" -}}
- name: MSK_BROKER_URL
  valueFrom:
    secretKeyRef:
      name: {{ include "msk.secretName" . }}
      key: brokerUrl
- name: MSK_RESULT_BACKEND
  valueFrom:
    secretKeyRef:
      name: {{ include "msk.secretName" . }}
      key: resultBackend
      optional: true
- name: MSK_QUEUE
  value: {{ .Values.broker.queue | quote }}
- name: MSK_NAMESPACE
  value: {{ .Values.broker.namespace | quote }}
- name: MSK_TASK_TIME_LIMIT_S
  value: {{ .Values.worker.taskTimeLimitSeconds | quote }}
- name: MSK_VISIBILITY_TIMEOUT_S
  value: {{ .Values.worker.visibilityTimeoutSeconds | quote }}
- name: MSK_MAX_STEPS_PER_SIMULATION
  value: {{ .Values.worker.maxStepsPerSimulation | quote }}
- name: MSK_MAX_SIMULATIONS_PER_MESSAGE
  value: {{ .Values.worker.maxSimulationsPerMessage | quote }}
{{- end -}}
