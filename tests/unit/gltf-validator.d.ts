// Minimal types for the Khronos glTF-Validator npm package (it ships none).
declare module 'gltf-validator' {
  export interface ValidatorIssue { code: string; message: string; severity: number; pointer?: string }
  export interface ValidatorReport {
    issues: { numErrors: number; numWarnings: number; numInfos: number; numHints: number; messages: ValidatorIssue[] };
    info?: Record<string, unknown>;
  }
  export function validateBytes(data: Uint8Array, options?: Record<string, unknown>): Promise<ValidatorReport>;
  export function validateString(json: string, options?: Record<string, unknown>): Promise<ValidatorReport>;
  export function version(): string;
}
